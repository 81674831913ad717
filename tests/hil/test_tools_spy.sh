#!/usr/bin/env bash
# `make spy`'s class path resolves on this Java, headless: lcm-spy's classes,
# jchart2d, and every contactd type found by lcm-spy's type database.
. "$(dirname "$0")/../unit/tools/env.sh"
cp=$(make --no-print-directory -s spy-classpath)
echo "class path: $cp"
exec java -Djava.awt.headless=true -cp "$cp" tools/spy/SpyCheck.java
