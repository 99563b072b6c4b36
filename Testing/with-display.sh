#!/bin/sh
# Runs a command on the display of the Xvfb fixture (xvfb-fixture.sh), or on $DISPLAY.
state=$1
shift
if [ -f "$state" ]; then
  read -r n pid < "$state"
  DISPLAY=":$n"
  export DISPLAY
elif [ -z "${DISPLAY:-}" ]; then
  echo "with-display.sh: no Xvfb fixture ($state) and no DISPLAY" >&2
  exit 1
fi
exec "$@"
