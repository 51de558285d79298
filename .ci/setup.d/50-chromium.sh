# Sourced by .ci/run: Debian's chromium for the dashboard's browser test
# (tests/fleet/dashboard/test_dashboard_browser.py drives it with Playwright; it never
# downloads a browser of its own). Installs the packages only when
# /usr/bin/chromium is missing, so a second run changes nothing. Exports
# MOTOPROFILE_CHROMIUM (the binary) and MOTOPROFILE_ARTIFACTS (where the test
# saves its screenshot, a CI artefact). A failed install only warns: the
# browser test then skips and says why.
_mp_chromium_setup() {
  if [ ! -x /usr/bin/chromium ]; then
    echo "== installing chromium from Debian's packages"
    if ! { apt-get update -qq \
        && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
          chromium fonts-dejavu-core >/dev/null; }; then
      echo "== warning: chromium could not be installed; the dashboard browser test will be skipped"
    fi
  fi
  export MOTOPROFILE_CHROMIUM=/usr/bin/chromium
  export MOTOPROFILE_ARTIFACTS="${MOTOPROFILE_ARTIFACTS:-${TMPDIR:-/tmp}/motoprofile-artifacts}"
  mkdir -p "$MOTOPROFILE_ARTIFACTS"
  if [ -x "$MOTOPROFILE_CHROMIUM" ]; then
    echo "== $("$MOTOPROFILE_CHROMIUM" --version 2>/dev/null || echo chromium): dashboard screenshot will be $MOTOPROFILE_ARTIFACTS/dashboard.png"
  fi
}
_mp_chromium_setup
unset -f _mp_chromium_setup
