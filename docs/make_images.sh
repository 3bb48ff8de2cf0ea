#!/bin/sh
# Regenerates docs/<preset>.png with the spume command at preview size: the last frame of each run,
# side by side with and without the angular method for Fig. 10-13 ((a) | (b)), the U corridor
# coloured by angular speed (Fig. 14).
# Usage: sh docs/make_images.sh   (from the repository root; about 15 minutes on 2 cores)
set -e
mkdir -p out/docs
cargo build --release --bin spume
for p in rotating-emitter two-boxes tornado; do
  ./target/release/spume run "$p" --preview --png --compare --out "out/docs/$p" 2> "out/docs/$p.log"
  tail -1 "out/docs/$p.log"
  last=$(ls out/docs/$p/compare_*.png | tail -1)
  cp "$last" "docs/$p.png"
done
for p in u-corridor dam-break still-tank; do
  ./target/release/spume run "$p" --preview --png --out "out/docs/$p" 2> "out/docs/$p.log"
  tail -1 "out/docs/$p.log"
  last=$(ls out/docs/$p/frame_*.png | tail -1)
  cp "$last" "docs/$p.png"
done
# The benchmark scene has only its base size: its last of 60 steps.
./target/release/spume run db128 --size base --png --out out/docs/db128 2> out/docs/db128.log
tail -1 out/docs/db128.log
cp "$(ls out/docs/db128/frame_*.png | tail -1)" docs/db128.png
