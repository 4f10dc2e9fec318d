#!/usr/bin/env bash
# Re-vendor the viewer's browser dependencies (three.js, lil-gui) from node_modules
# into service/static/vendor, with their licence files, so the page needs no build step and
# no internet access. Versions come from package.json / package-lock.json:
# bump them there, run `npm install`, then run this script and commit service/static/vendor.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ ! -f node_modules/three/package.json ] || [ ! -f node_modules/lil-gui/package.json ]; then
    npm ci --no-audit --no-fund
fi

three=node_modules/three
lil=node_modules/lil-gui
out=service/static/vendor
rm -rf "$out"
mkdir -p "$out/three/addons" "$out/lil-gui"

# three.js: the core build and the addons the viewer imports. addons/ mirrors the
# package's examples/jsm (what its "three/addons/*" export maps to), so the addons'
# relative imports (../utils/...) resolve unchanged. (No folder is called build/: the
# repo's .gitignore ignores those.)
cp "$three/LICENSE" "$out/three/LICENSE"
cp "$three/build/three.module.js" "$three/build/three.core.js" "$out/three/"
for f in loaders/GLTFLoader.js controls/OrbitControls.js \
         utils/BufferGeometryUtils.js utils/SkeletonUtils.js; do
    mkdir -p "$out/three/addons/$(dirname "$f")"
    cp "$three/examples/jsm/$f" "$out/three/addons/$f"
done

# lil-gui: the ES module (it injects its own stylesheet) and its licence.
cp "$lil/LICENSE.md" "$out/lil-gui/LICENSE.md"
cp "$lil/dist/lil-gui.esm.js" "$out/lil-gui/lil-gui.esm.js"

# Every relative import inside the vendored files must resolve to a vendored file.
status=0
while IFS= read -r file; do
    dir=$(dirname "$file")
    while IFS= read -r rel; do
        if [ ! -f "$dir/$rel" ]; then
            echo "missing: $file imports $rel" >&2
            status=1
        fi
    done < <(grep -oE "from '\.{1,2}/[^']+'" "$file" | sed -E "s/^from '(.*)'$/\1/")
done < <(find "$out" -name '*.js')
[ "$status" -eq 0 ] || exit "$status"

version() { node -p "require('./$1/package.json').version"; }
{
    echo "three $(version "$three")"
    echo "lil-gui $(version "$lil")"
} > "$out/VERSIONS.txt"
cat "$out/VERSIONS.txt"
