#!/usr/bin/env bash
# warp-lang for the GPU machine, in two pieces that each fit one device call beside .whl/ (64 MiB a
# call): .warp1/warp-gpu.part00 and .warp2/warp-gpu.part01, an xz tarball of the wheel without what
# the GPU does not use (the CPU compiler warp-clang.so, examples, tests). Run from the project root;
# then see benchmarks/gpu_warp.sh for the two calls.
set -euo pipefail
cd "$(git rev-parse --show-toplevel)"
for d in /.warp1/ /.warp2/; do grep -qx "$d" .git/info/exclude 2>/dev/null || echo "$d" >> .git/info/exclude; done
tmp=$(mktemp -d)
python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
  --platform manylinux_2_28_x86_64 -d "$tmp" warp-lang==1.20.1
mkdir "$tmp/site" && (cd "$tmp/site" && python3 -m zipfile -e "$tmp"/warp_lang-*.whl .)
rm -rf "$tmp/site/warp/examples" "$tmp/site/warp/tests" "$tmp/site/warp/bin/warp-clang.so"
tar -C "$tmp/site" -cJf "$tmp/warp-gpu.tar.xz" .
split -b 43000000 -d "$tmp/warp-gpu.tar.xz" "$tmp/warp-gpu.part"
mkdir -p .warp1 .warp2 && mv "$tmp/warp-gpu.part00" .warp1/ && mv "$tmp/warp-gpu.part01" .warp2/
rm -rf "$tmp"
du -b .whl .warp1 .warp2
