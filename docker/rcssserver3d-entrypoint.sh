#!/bin/sh
# rcssserver3d-entrypoint.sh -- entry point of the tfswalk-rcssserver3d image
# (docker/rcssserver3d.Dockerfile): upstream rcssserver3d 0.7.3 set up for training.
#
#   rcssserver3d-entrypoint.sh [EXTRA_SERVER_ARGS...]
#       write this run's configuration scripts, start rcssserver3d, wait for it
#   rcssserver3d-entrypoint.sh --write-config DIR SPARK_RB RCSSSERVER3D_RB
#       only write DIR/spark.rb and DIR/rcssserver3d.rb from the two given stock
#       scripts, then exit (no server is started; the tests use this)
#
# Environment (defaults in brackets):
#   RCSS_MODE          [sync]   sync: $agentSyncMode = true and $enableRealTimeMode = false,
#                               the server steps as fast as the agents send (syn);
#                      realtime: the stock timing (real time on, sync off)
#   RCSS_RULES         [trial]  trial: referee rules that disturb a lone walking robot are
#                               neutralised (no kick-off, no beam noise, no fall/ground fouls,
#                               no charging ...); standard: the stock rules
#   RCSS_AGENT_PORT    [3100]   RCSS_MONITOR_PORT [3200]
#   RCSS_PREFIX        [/opt/simspark]       the server's install prefix
#   RCSS_CONFIG_DIR    [$HOME/.simspark]     where the per-run scripts are written
#
# The installed scripts are never edited: every start writes fresh copies. In the copy of
# spark.rb $threadedAgentControl and $serverMultiThreadedMode are switched off (0.7.3
# deadlocks when an agent disconnects and segfaults when a monitor connects otherwise).
set -eu

me=rcssserver3d-entrypoint

die() {
    echo "$me: $*" >&2
    exit 2
}

# Settings from the environment, checked before anything is written.
read_settings() {
    mode=${RCSS_MODE:-sync}
    rules=${RCSS_RULES:-trial}
    case "$mode" in
        sync) sync=true realtime=false ;;
        realtime) sync=false realtime=true ;;
        *) die "RCSS_MODE must be sync or realtime, not '$mode'" ;;
    esac
    case "$rules" in
        trial | standard) ;;
        *) die "RCSS_RULES must be trial or standard, not '$rules'" ;;
    esac
}

# write_config DIR SPARK_RB RCSSSERVER3D_RB: DIR/spark.rb and DIR/rcssserver3d.rb.
# Each edit is anchored on a line of the stock script; a missing anchor is an error (the
# stock script is not the 0.7.3 one) rather than a silently unchanged setting.
write_config() {
    dir=$1 spark_rb=$2 rcss_rb=$3
    [ -r "$spark_rb" ] || die "cannot read $spark_rb"
    [ -r "$rcss_rb" ] || die "cannot read $rcss_rb"
    mkdir -p "$dir" || die "cannot create $dir"

    {
        echo "# written by $me from $spark_rb (threaded agent control and"
        echo "# multi-threaded server off); a fresh copy is written at every start"
        awk '
            /^\$threadedAgentControl = /    { print "$threadedAgentControl = false"; a = 1; next }
            /^\$serverMultiThreadedMode = / { print "$serverMultiThreadedMode = false"; s = 1; next }
            { print }
            END { if (!a || !s) exit 3 }
        ' "$spark_rb"
    } > "$dir/spark.rb.tmp" || {
        rm -f "$dir/spark.rb.tmp"
        die "$spark_rb has no \$threadedAgentControl or \$serverMultiThreadedMode line"
    }

    {
        echo "# written by $me from $rcss_rb: mode=$mode rules=$rules;"
        echo "# a fresh copy is written at every start"
        # spark.rb sets $agentSyncMode = false itself and runs first, so the value must be
        # set in this script, before sparkSetupServer() reads it.
        awk -v sync="$sync" -v realtime="$realtime" '
            /^\$enableRealTimeMode = / { print "$enableRealTimeMode = " realtime; r = 1; next }
            /^sparkSetupServer\(\)/    { print "$agentSyncMode = " sync; s = 1 }
            { print }
            END { if (!r || !s) exit 3 }
        ' "$rcss_rb"
    } > "$dir/rcssserver3d.rb.tmp" || {
        rm -f "$dir/spark.rb.tmp" "$dir/rcssserver3d.rb.tmp"
        die "$rcss_rb has no \$enableRealTimeMode or sparkSetupServer() line"
    }
    if [ "$rules" = trial ]; then
        cat >> "$dir/rcssserver3d.rb.tmp" <<'EOF'

# trial rules: nothing of the referee disturbs a lone walking robot
addSoccerVar('AutomaticKickOff', false)
addSoccerVar('WaitBeforeKickOff', 1.0e9)
addSoccerVar('StartAnyFieldPosition', true)
addSoccerVar('BeamNoiseXY', 0.0)
addSoccerVar('BeamNoiseAngle', 0.0)
addSoccerVar('RuleHalfTime', 1.0e7)
addSoccerVar('NotStandingMaxTime', 1.0e6)
addSoccerVar('GoalieNotStandingMaxTime', 1.0e6)
addSoccerVar('GroundMaxTime', 1.0e6)
addSoccerVar('GoalieGroundMaxTime', 1.0e6)
addSoccerVar('MaxPlayersInsideOwnArea', 11)
addSoccerVar('MaxTouchGroupSize', 22)
addSoccerVar('UseCharging', false)
addSoccerVar('FoulOnSelfCollisions', false)
addSoccerVar('PrintSelfCollisions', false)
EOF
    fi

    mv -f "$dir/spark.rb.tmp" "$dir/spark.rb"
    mv -f "$dir/rcssserver3d.rb.tmp" "$dir/rcssserver3d.rb"
}

if [ "${1:-}" = --write-config ]; then
    [ $# -eq 4 ] || die "usage: $0 --write-config DIR SPARK_RB RCSSSERVER3D_RB"
    read_settings
    write_config "$2" "$3" "$4"
    exit 0
fi

read_settings
prefix=${RCSS_PREFIX:-/opt/simspark}
conf=${RCSS_CONFIG_DIR:-${HOME:?HOME is unset}/.simspark}
agent_port=${RCSS_AGENT_PORT:-3100}
monitor_port=${RCSS_MONITOR_PORT:-3200}
[ -x "$prefix/bin/rcssserver3d" ] || die "no server at $prefix/bin/rcssserver3d"
write_config "$conf" "$prefix/share/simspark/spark.rb" "$prefix/share/rcssserver3d/rcssserver3d.rb"
export LD_LIBRARY_PATH="$prefix/lib/simspark:$prefix/lib/rcssserver3d${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
cd "$HOME" 2>/dev/null || cd "$conf"
echo "$me: rcssserver3d 0.7.3, mode=$mode rules=$rules, agents on $agent_port, monitors on $monitor_port" >&2

# Supervision instead of `exec`: rcssserver3d ignores SIGTERM and ends cleanly only on
# SIGINT, while `docker stop` (and compose) send SIGTERM. So this shell stays PID 1, starts
# the server as its child, and forwards both TERM and INT to it as SIGINT; a plain exec
# would leave the server to be SIGKILLed after the stop timeout. (The server installs its
# own SIGINT handler, so the SIGINT that sh ignores in background jobs does not matter.)
# `wait` returns early (status > 128) when a trapped signal arrives, hence the loop: it
# waits again until the server itself has ended, then exits with the server's status.
# The trap is in place before the server starts, so a stop that comes at once is not lost.
server=
stop_asked=
trap 'stop_asked=1; [ -n "$server" ] && kill -INT "$server" 2>/dev/null || :' INT TERM
"$prefix/bin/rcssserver3d" --init-script-prefix "$conf" --script-path "$conf/rcssserver3d.rb" \
    --agent-port "$agent_port" --server-port "$monitor_port" "$@" &
server=$!
[ -n "$stop_asked" ] && kill -INT "$server" 2>/dev/null
while :; do
    status=0
    wait "$server" || status=$?
    kill -0 "$server" 2>/dev/null || break
done
exit "$status"
