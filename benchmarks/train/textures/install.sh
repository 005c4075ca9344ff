#!/usr/bin/env bash
# The photo textures of the shipped "realistic" recipes: photographs and terrain textures from
# two Debian packages under free licences (versions pinned; see README.md beside this file),
# linked into one folder for `--textures` / `data.textures`. Nothing is committed or downloaded
# outside the package registry.
#   bash benchmarks/train/textures/install.sh [OUT]      (default: target/photo-textures)
set -euo pipefail
out="${1:-target/photo-textures}"
pkgs=(mate-backgrounds=1.26.0-1 colobot-common-textures=0.2.0-2)
if ! dpkg-query -W mate-backgrounds colobot-common-textures >/dev/null 2>&1; then
    apt-get install -y --no-install-recommends "${pkgs[@]}"
fi
for p in mate-backgrounds colobot-common-textures; do
    have=$(dpkg-query -W -f '${Version}' "$p")
    want=$(printf '%s\n' "${pkgs[@]}" | sed -n "s/^$p=//p")
    if [ "$have" != "$want" ]; then
        echo "warning: $p is $have, the shipped weights used $want: the texture fingerprint will differ" >&2
    fi
done
rm -rf "$out.tmp"
mkdir -p "$out.tmp"
# Photographs (nature) and terrain/material textures; wallpapers with logos, flat gradients and
# the game's interface images are left out.
for f in /usr/share/backgrounds/mate/nature/*.jpg; do
    ln -s "$f" "$out.tmp/mate-$(basename "$f")"
done
for f in /usr/share/games/colobot/textures/{back,chili,cloud,desert,dirty,green,lava,mars,mix,moon,relief}*.png; do
    ln -s "$f" "$out.tmp/colobot-$(basename "$f")"
done
rm -rf "$out"
mv "$out.tmp" "$out"
echo "$(ls "$out" | wc -l) textures in $out"
