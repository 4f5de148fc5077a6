# Sourced by the farm job tests: the small demo shot they run, the single `hairdeform deform`
# run each job must reproduce, and the byte-for-byte comparison with it.
# Needs $hairdeform and $work set by the caller.

settings='{"mode": "swing_pinned", "velocity_source": "frames"}'

# make_shot: a 6-frame, 800-curve demo shot in $work/demo/inputs ($in).
make_shot() {
  "$hairdeform" demo --curves 800 --frames 6 --out "$work/demo" >/dev/null
  in="$work/demo/inputs"
}

# one_run: the whole shot in one process, from the groom itself (not a cached capture), into
# $work/one, with the outputs the jobs write.
one_run() {
  echo "$settings" > "$work/one.params.json"
  "$hairdeform" deform --groom "$in/groom.bgeo.sc" --guides-rest "$in/guides_rest.bgeo.sc" \
    --guides-anim "$in/guides_anim.\$F4.bgeo.sc" --skin-rest "$in/skin_rest.obj" \
    --skin-anim "$in/skin_anim.\$F4.bgeo.sc" --frames 1-6 --params "$work/one.params.json" \
    --out "$work/one/groom.\$F4.bgeo.sc" --out "$work/one/groom.usda" \
    --out "$work/one/vtk/groom.\$F4.vtp" 2>/dev/null
}

# same_as_one_run NAME DIR: every file of the single run is in DIR with the same bytes.
same_as_one_run() {
  local name="$1" dir="$2" compared=0 file
  while IFS= read -r file; do
    cmp "$work/one/$file" "$dir/$file" || { echo "$name: $file differs from one run"; exit 1; }
    compared=$((compared + 1))
  done < <(cd "$work/one" && find . -type f | sort)
  [ "$compared" -eq 14 ] || { echo "$name: compared $compared files, expected 14"; exit 1; }
}

# shot_report_covers_the_shot FILE: the assembled report lists frames 1-6 and the settings.
shot_report_covers_the_shot() {
  python3 - "$1" <<'PY'
import json, sys
shot = json.load(open(sys.argv[1]))
frames = [f["frame"] for f in shot["frames"]]
assert frames == [1, 2, 3, 4, 5, 6], frames
assert shot["params"]["velocity_source"] == "frames" and shot["velocity"] == "centred", shot["velocity"]
PY
}
