#!/usr/bin/env bash
# lintian on the package: every tag it reports is printed; an error fails.
# The warnings left, and why, are in docs/service.md ("The package").
set -u
deb=${1:?usage: tests/service/lintian.sh DEB}
command -v lintian >/dev/null || { echo "lintian: not installed (scripts/install-deps.sh installs it)" >&2; exit 1; }
out=$(lintian --fail-on error --display-info --tag-display-limit 0 "$deb" 2>&1); rc=$?
echo "${out:-lintian: no tags}" | sed 's/^/lintian: /'
e=$(grep -c '^E: ' <<<"$out"); w=$(grep -c '^W: ' <<<"$out")
echo "lintian: $e errors, $w warnings"
[ $rc -eq 0 ]
