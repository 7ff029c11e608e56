# Sourced by web.sh and test.sh: Node and npm from Debian when missing, then the page's node
# packages (three.js for the page; playwright-core and binaryen for the tests and the build)
# at the versions web/package-lock.json pins, installed again only when the lock file changes.
apt_install() {
  if [ "$(id -u)" = 0 ]; then apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@"
  else sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@"; fi
}
command -v npm >/dev/null || apt_install nodejs npm
if ! cmp -s web/package-lock.json web/node_modules/.pnvs-installed 2>/dev/null; then
  (cd web && npm ci --no-audit --no-fund --loglevel=error && cp package-lock.json node_modules/.pnvs-installed)
fi
