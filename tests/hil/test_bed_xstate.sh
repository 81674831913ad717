#!/usr/bin/env bash
# The bed keeps every task's vector registers: threads of one process (one
# host process under the user-mode kernel) and separate processes, each
# holding its own AVX2 values, and AVX-512 values (ZMM upper halves,
# ZMM16-31, opmask registers) where the CPU has them, across futex hand-overs
# to each other, sleeps, syscall bursts and preempted spins, beside a thread
# that fills every register with junk and one running memcpy. What the bed
# does on this CPU is printed by can-env (mode line); the widening shim's own
# per-task bookkeeping is tested from the host by uml_xstate_check.sh.
set -euo pipefail
bin=build/bin/hil/bed_xstate
grep -o -w -m1 'avx512f' /proc/cpuinfo >/dev/null && echo "CPU has AVX-512: its registers are checked" ||
  echo "CPU has no AVX-512: AVX2 registers are checked"
$bin threads 6 400
$bin procs 4 300
