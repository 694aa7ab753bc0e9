#!/usr/bin/env bash
# Builds oneTBB's libtbb with ThreadSanitizer, from the upstream source of the version Debian has
# installed (Debian's own archive: pool/main/o/onetbb), into OUT_DIR/lib. The tsan step of
# scripts/test.sh runs the pipeline tests with it first on LD_LIBRARY_PATH.
#
# Why: Debian's libtbb.so is not instrumented. Every hand-over in the flow graph (a message put
# into a node, a task taken by another worker, wait_for_all) synchronises inside it, where TSan
# sees nothing, so every access to a frame after a hand-over looked raced, and the suppressions
# that silenced that had to name frames (apply_body_task_bypass, try_put_task, ...) that every
# stage body runs under: they would have hidden a real race in stage code too. With this library
# TSan sees oneTBB's synchronisation and tests/unit/pipeline/tsan.supp names no oneTBB frame.
# The test programs are still compiled against Debian's headers (the same version) and linked
# against Debian's libtbb.so.12: only the dynamic loader picks this one (same soname), for the
# programs and for the libraries that use oneTBB (OpenCV), so no rebuild of unstack is needed.
#
# Usage: scripts/tbb-tsan.sh OUT_DIR   (does nothing when OUT_DIR/lib/libtbb.so.12 exists)
set -euo pipefail
out="${1:?usage: scripts/tbb-tsan.sh OUT_DIR}"
if [ -e "$out/lib/libtbb.so.12" ]; then
  echo "tbb-tsan: $out/lib/libtbb.so.12 exists"
  exit 0
fi
version="$(dpkg-query -W -f='${Version}' libtbb-dev)"  # e.g. 2021.8.0-2+deb12u1
upstream="${version%%-*}"
# SHA-256 of the upstream tarball, from Debian's signed .dsc of onetbb 2021.8.0-2+deb12u1.
case "$upstream" in
  2021.8.0) sha256=7e9111b8bb59c8800bf6d0b06afe7b0891937443d2dae1ee1101c8e2ede6a7ef ;;
  *) echo "tbb-tsan: no checksum known for oneTBB $upstream (libtbb-dev $version): add it here" >&2
     exit 1 ;;
esac
tarball="onetbb_${upstream}.orig.tar.xz"
mkdir -p "$out/src" "$out/lib"
if ! echo "$sha256  $out/src/$tarball" | sha256sum -c --status - 2>/dev/null; then
  curl -fsSL --retry 3 --max-time 300 -o "$out/src/$tarball" \
    "http://deb.debian.org/debian/pool/main/o/onetbb/$tarball"
  echo "$sha256  $out/src/$tarball" | sha256sum -c --quiet -
fi
rm -rf "$out/src/oneTBB-$upstream"
tar -C "$out/src" -xf "$out/src/$tarball"
cmake -S "$out/src/oneTBB-$upstream" -B "$out/build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DTBB_SANITIZE=thread -DTBB_TEST=OFF -DTBB_EXAMPLES=OFF -DTBB_STRICT=OFF -DTBBMALLOC_BUILD=OFF \
  >/dev/null
cmake --build "$out/build" -j "$(nproc)" --target tbb
found="$(find "$out/build" -name 'libtbb.so.12*' -type f | head -n 1)"
[ -n "$found" ] || { echo "tbb-tsan: no libtbb.so.12 built under $out/build" >&2; exit 1; }
cp "$found" "$out/lib/libtbb.so.12"
echo "tbb-tsan: $out/lib/libtbb.so.12 (oneTBB $upstream, -fsanitize=thread)"
