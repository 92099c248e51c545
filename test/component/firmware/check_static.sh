#!/usr/bin/env bash
# check_static.sh BINARY [EMULATOR...]: the binary exists, `file` calls it statically linked, and
# the binary itself reports static linkage when run (under the emulator for a cross build).
set -u
bin=$1; shift
if [ ! -x "$bin" ]; then
  echo "FAIL: $bin missing: build its preset first (./toolchain/check builds every preset)"
  exit 1
fi
desc=$(file -b "$bin")
echo "file: $desc"
case "$desc" in
  *"statically linked"*|*"static-pie linked"*) ;;
  *) echo "FAIL: $bin is not statically linked"; exit 1 ;;
esac
out=$("$@" "$bin" --version 2>&1) || { echo "FAIL: $bin --version exited $?"; echo "$out"; exit 1; }
echo "$out"
echo "$out" | grep -q '^linkage: statically linked$' || { echo "FAIL: the binary does not report static linkage"; exit 1; }
echo "$out" | grep -q '^target: ' || { echo "FAIL: no target line"; exit 1; }
self=$("$@" "$bin" --self-test 2>&1) || { echo "FAIL: self-test: $self"; exit 1; }
echo "$self"
echo "PASS"
