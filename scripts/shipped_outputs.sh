#!/usr/bin/env bash
# Every shipped output of a flexlink CLI into one folder, so that two builds can be
# compared byte for byte (a refactor must not change them; issues 33 and 35 ask it):
#
#   scripts/shipped_outputs.sh OUT [FLEXLINK]     # FLEXLINK: default target/release/flexlink
#   scripts/shipped_outputs.sh --compare A B      # what differs, wall-clock figures aside
#
# It writes `flexlink paper`, `compare`, `run` of every shipped scenario, `excite`, the
# documented identify + validate of the real Quanser record (when ../shared/realdata is
# there), `tune scenarios/tune/tip_deflection.toml --seed 1`, and the lockstep rig
# against `emulate` for paper case 3 and quanser_rfl.toml on loopback. About 45 s here.
set -u
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--compare" ]; then
    a=$2 b=$3 status=0
    # Each text file with its folder's own path replaced; wall-clock figures left out:
    # timing.json, the rig's compute time and timing columns, tune's "seconds".
    normal() { sed -e "s#$1#OUT#g" -e '/"seconds":/d' -e 's/evaluations in [0-9.]* s/evaluations in T s/' "$2"; }
    while read -r f; do
        rel=${f#"$a"/}
        case "$rel" in
            *timing.json | *rig_compute_us* | rig-*/report.html | *.log) continue ;;
            rig-*/trajectory.csv)
                diff -q <(rev "$f" | cut -d, -f4- | rev) <(rev "$b/$rel" | cut -d, -f4- | rev) >/dev/null ;;
            *.png | *.pdf | *.gif) cmp -s "$f" "$b/$rel" ;;
            *) diff -q <(normal "$a" "$f") <(normal "$b" "$b/$rel") >/dev/null ;;
        esac || { echo "differs: $rel"; status=1; }
    done < <(find "$a" -type f | sort)
    diff <(cd "$a" && find . -type f | sort) <(cd "$b" && find . -type f | sort) >/dev/null ||
        { echo "the two hold different files"; status=1; }
    [ $status = 0 ] && echo "the same (wall-clock figures aside)"
    exit $status
fi
out=${1:?usage: scripts/shipped_outputs.sh OUT [FLEXLINK] | --compare A B}
cli=${2:-target/release/flexlink}
rm -rf "$out" && mkdir -p "$out"
run() { local name=$1; shift; "$cli" "$@" --out "$out/$name" >"$out/$name.log" 2>&1 || echo "$name: exit $?"; }
run paper paper
run compare compare
for s in scenarios/*.toml; do run "run-$(basename "$s" .toml)" run "$s"; done
run excite excite scenarios/quanser_rfl.toml --signal prbs --closed-loop-kp 5
record=../shared/realdata/quanser_flexlink_closedloop_random_1khz.csv
if [ -f "$record" ]; then
    run identify identify "$record" --scenario scenarios/quanser_rfl.toml \
        --columns encoder=theta,strain=alpha --range 0..40 --windows 40 \
        --fit plant.beam.ei,plant.beam.hub_inertia,plant.viscous_friction,plant.damping_ratio,plant.coulomb_friction_nm,sensors.strain.gain \
        --validate "$record" --validate-range 40..60
    run validate validate "$record" --scenario "$out/identify/identified.toml" \
        --columns encoder=theta,strain=alpha --range 40..60
fi
run tune tune scenarios/tune/tip_deflection.toml --seed 1
for s in paper_case3 quanser_rfl; do
    port=$((20000 + RANDOM % 20000))
    "$cli" rig "scenarios/$s.toml" --listen "127.0.0.1:$port" --wait-s 30 --out "$out/rig-$s" \
        >"$out/rig-$s.log" 2>&1 &
    sleep 0.5
    run "emulate-$s" emulate "scenarios/$s.toml" --controller "127.0.0.1:$port" --lockstep
    wait
done
echo "wrote $out"
