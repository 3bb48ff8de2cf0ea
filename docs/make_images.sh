#!/bin/sh
# Regenerates the README images with the spume command, 800 x 600 per view (--viewport; the foam's
# screen maps follow: 400 x 300 at the default projective spacing 2, as in the paper's Table 1).
# Each image is the last frame of its run:
#   docs/rotating-emitter.png, two-boxes.png, tornado.png   Fig. 10, 12, 13: with the method (left)
#                                                            and without (right), compare_NNNN.png
#   docs/rotating-emitter-overlay.png                        Fig. 15: the same run's frame, method
#                                                            white and baseline red (--color comparison)
#   docs/u-corridor.png                                      Fig. 14: foam coloured by angular speed
#   docs/dam-break.png, still-tank.png, db128.png            with (left) and without (right), plain
#                                                            colours
# Every run also leaves its animation (animation.png, an APNG) and log in $OUT/<preset>/.
# Usage: sh docs/make_images.sh   (from the repository root; tens of minutes on 2 cores)
# Settings from the environment, for a quick check of the script:
#   SIZE=preview  VIEWPORT=800x600  FRAMES=(the scene's)  PRESETS="rotating-emitter two-boxes ..."
#   OUT=out/docs  DEST=docs  SPUME=(a built spume; default: cargo build --release and use it)
# e.g. SIZE=tiny VIEWPORT=160x120 FRAMES=3 PRESETS=rotating-emitter DEST=out/docs-check sh docs/make_images.sh
set -e
SIZE=${SIZE:-preview}
VIEWPORT=${VIEWPORT:-800x600}
PRESETS=${PRESETS:-"rotating-emitter two-boxes tornado u-corridor dam-break still-tank db128"}
OUT=${OUT:-out/docs}
DEST=${DEST:-docs}
if [ -z "$SPUME" ]; then
  cargo build --release --bin spume
  SPUME=${CARGO_TARGET_DIR:-target}/release/spume
fi
mkdir -p "$OUT" "$DEST"

# run PRESET SIZE ARGS...: one run into $OUT/PRESET, its log beside it.
run() {
  p=$1
  sz=$2
  shift 2
  set -- "$@" --png --viewport "$VIEWPORT" --out "$OUT/$p"
  if [ -n "$FRAMES" ]; then
    set -- "$@" --frames "$FRAMES"
  fi
  rm -rf "${OUT:?}/$p"
  "$SPUME" run "$p" --size "$sz" "$@" 2> "$OUT/$p.log" || {
    tail -5 "$OUT/$p.log"
    exit 1
  }
  tail -1 "$OUT/$p.log"
}

# last PRESET PATTERN: the last file of the run matching PATTERN (frame_ or compare_).
last() {
  ls "$OUT/$1/$2"*.png | tail -1
}

for p in $PRESETS; do
  case $p in
    rotating-emitter | two-boxes | tornado)
      run "$p" "$SIZE" --compare --color comparison
      cp "$(last "$p" compare_)" "$DEST/$p.png"
      if [ "$p" = rotating-emitter ]; then
        cp "$(last "$p" frame_)" "$DEST/$p-overlay.png"
      fi
      ;;
    u-corridor)
      run "$p" "$SIZE" --color angular
      cp "$(last "$p" frame_)" "$DEST/$p.png"
      ;;
    db128)
      # The benchmark scene has only its base size (and tiny): its last of 60 steps.
      if [ "$SIZE" = tiny ]; then sz=tiny; else sz=base; fi
      run "$p" "$sz" --compare --color plain
      cp "$(last "$p" compare_)" "$DEST/$p.png"
      ;;
    *)
      run "$p" "$SIZE" --compare --color plain
      cp "$(last "$p" compare_)" "$DEST/$p.png"
      ;;
  esac
done
