#!/bin/sh
# One Xvfb server for all rendering tests of a ctest run (a ctest fixture).
#   xvfb-fixture.sh start STATEFILE   start a server on a free display, write "display pid"
#   xvfb-fixture.sh stop STATEFILE    stop it
# Starting one server per test with `xvfb-run -a` raced under parallel ctest.
set -eu
cmd=$1
state=$2
case "$cmd" in
start)
  if [ -f "$state" ]; then
    read -r n pid < "$state" || true
    if [ -n "${pid:-}" ] && kill -0 "$pid" 2>/dev/null; then
      echo "Xvfb already running on :$n"; exit 0
    fi
  fi
  n=140
  while [ -e "/tmp/.X$n-lock" ] || [ -e "/tmp/.X11-unix/X$n" ]; do
    n=$((n + 1))
    [ $n -gt 400 ] && { echo "no free X display number"; exit 1; }
  done
  Xvfb ":$n" -screen 0 1024x768x24 -nolisten tcp -noreset >/dev/null 2>&1 &
  pid=$!
  i=0
  while [ ! -e "/tmp/.X11-unix/X$n" ]; do
    kill -0 "$pid" 2>/dev/null || { echo "Xvfb :$n failed to start"; exit 1; }
    i=$((i + 1))
    [ $i -gt 200 ] && { echo "Xvfb :$n did not come up in 20 s"; kill "$pid"; exit 1; }
    sleep 0.1
  done
  echo "$n $pid" > "$state"
  echo "Xvfb running on :$n (pid $pid)"
  ;;
stop)
  if [ -f "$state" ]; then
    read -r n pid < "$state" || true
    [ -n "${pid:-}" ] && kill "$pid" 2>/dev/null || true
    rm -f "$state"
  fi
  ;;
*)
  echo "usage: $0 start|stop STATEFILE"; exit 2 ;;
esac
