#!/bin/sh
# expect_output.sh REGEX COMMAND [ARG...]: runs COMMAND, shows its output, and passes only when
# it exits 0 and a line of its stdout and stderr matches the extended REGEX. ctest's
# PASS_REGULAR_EXPRESSION alone would ignore the exit status: a tool that printed the line
# and then crashed would pass.
regex=$1
shift
out=$("$@" 2>&1)
status=$?
printf '%s\n' "$out"
if [ "$status" -ne 0 ]; then
  echo "expect_output: '$*' exited with status $status" >&2
  exit 1
fi
if ! printf '%s\n' "$out" | grep -E -q -- "$regex"; then
  echo "expect_output: no line of '$*' matches '$regex'" >&2
  exit 1
fi
