#!/usr/bin/env bash
# Fetches uPlot from the npm registry (`npm pack uplot@VERSION`) and verifies it against the
# version and SHA-256 checksums recorded in reports/assets/VENDORED.md; then checks that the
# copies in reports/assets are those files.
# Usage: scripts/vendor-uplot.sh             verify (exit 0: the vendored files are the package's)
#        scripts/vendor-uplot.sh --install   verify the package, then copy its files to reports/assets
#        scripts/vendor-uplot.sh --version X print the checksums of version X (to record in VENDORED.md)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ASSETS="$ROOT/reports/assets"
RECORD="$ASSETS/VENDORED.md"
command -v npm >/dev/null || { echo "vendor-uplot: needs npm (Debian: apt-get install npm)" >&2; exit 1; }

mode=verify
version=$(grep -oE 'version \*\*[0-9]+\.[0-9]+\.[0-9]+\*\*' "$RECORD" | grep -oE '[0-9]+\.[0-9]+\.[0-9]+')
case "${1:-}" in
  "") ;;
  --install) mode=install ;;
  --version) mode=print; version="${2:?vendor-uplot: --version needs a version, e.g. 1.6.32}" ;;
  *) echo "vendor-uplot: unknown argument '$1' (expected --install or --version X.Y.Z)" >&2; exit 1 ;;
esac

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(cd "$work" && npm pack --silent "uplot@$version" >/dev/null)
tar -xzf "$work/uplot-$version.tgz" -C "$work"
# The package's files under the names they have here.
mkdir "$work/assets"
cp "$work/package/dist/uPlot.iife.min.js" "$work/package/dist/uPlot.min.css" "$work/assets/"
cp "$work/package/LICENSE" "$work/assets/uPlot-LICENSE"
header=$(head -c 80 "$work/assets/uPlot.iife.min.js")
case "$header" in
  *"(v$version)"*) ;;
  *) echo "vendor-uplot: uplot@$version: uPlot.iife.min.js says '$header'" >&2; exit 1 ;;
esac

if [ "$mode" = print ]; then
  (cd "$work/assets" && sha256sum uPlot.iife.min.js uPlot.min.css uPlot-LICENSE)
  exit 0
fi
grep -E '^[0-9a-f]{64}  uPlot' "$RECORD" > "$work/SHA256SUMS"
[ "$(wc -l < "$work/SHA256SUMS")" -eq 3 ] || { echo "vendor-uplot: $RECORD: expected 3 checksum lines" >&2; exit 1; }
(cd "$work/assets" && sha256sum --quiet -c "$work/SHA256SUMS") ||
  { echo "vendor-uplot: uplot@$version from npm does not match the checksums in reports/assets/VENDORED.md" >&2; exit 1; }
echo "vendor-uplot: uplot@$version from npm matches reports/assets/VENDORED.md" >&2
if [ "$mode" = install ]; then
  cp "$work/assets/"* "$ASSETS/"
  echo "vendor-uplot: installed into reports/assets" >&2
fi
(cd "$ASSETS" && sha256sum --quiet -c "$work/SHA256SUMS") ||
  { echo "vendor-uplot: reports/assets differs from uplot@$version (run with --install to restore it)" >&2; exit 1; }
echo "vendor-uplot: reports/assets holds uplot@$version unmodified" >&2
