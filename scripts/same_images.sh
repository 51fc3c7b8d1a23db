#!/usr/bin/env bash
# Checks that two glint binaries write byte-identical images for every scene of the corpus test
# (tests/corpus.tsv), the HW3 scenes at a few samples per pixel (SPP, default 4) to keep it quick.
# Use it to show that a speed change leaves every image exactly as it was.
#   scripts/same_images.sh BINARY_A BINARY_B [SPP]
# Prints one line per differing image and a summary; exit status 1 when any differ.
set -euo pipefail
cd "$(dirname "$0")/.."
a=$1 b=$2 spp=${3:-4}
S=${GLINT_SCENES:-../shared/scenes}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
scenes=$(grep -v '^#' tests/corpus.tsv | cut -f1 | sort -u)
diff=0 total=0
for s in $scenes; do
    flags=(--quiet)
    case $s in hw3/*) flags+=(--spp "$spp");; esac
    grep -v '^#' tests/corpus.tsv | grep -F "$s" | cut -f6 | grep -q cull && flags+=(--cull-backfaces)
    rm -rf "$out/a" "$out/b"
    # A scene the older build cannot render (say, a format it does not read) is skipped, saying so.
    if ! "$a" render "${flags[@]}" -o "$out/a" "$S/$s" 2>/dev/null; then
        echo "skipped: A cannot render $s"
        continue
    fi
    if ! "$b" render "${flags[@]}" -o "$out/b" "$S/$s" 2>/dev/null; then
        echo "differs: B cannot render $s"
        diff=$((diff + 1))
        continue
    fi
    for f in "$out"/a/*.png; do
        total=$((total + 1))
        if ! cmp -s "$f" "$out/b/$(basename "$f")"; then
            echo "differs: $s $(basename "$f")"
            diff=$((diff + 1))
        fi
    done
done
echo "$((total - diff)) of $total images identical"
[ "$diff" -eq 0 ]
