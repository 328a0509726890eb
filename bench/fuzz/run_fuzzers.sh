#!/usr/bin/env bash
# Builds a libFuzzer harness for each drone_io importer with clang
# (-fsanitize=fuzzer,address,undefined; every sanitizer report is fatal),
# seeds each with a valid file of its format, and runs each for
# ${FUZZ_SECONDS:-60} s. Prints the exec count per harness and the number of
# crashes; exits 1 when any harness crashed. Run from anywhere:
#   bench/fuzz/run_fuzzers.sh            (FUZZ_SECONDS=10 for a quick look)
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
OUT="${FUZZ_OUT:-$ROOT/build_fuzz}"
SECONDS_EACH="${FUZZ_SECONDS:-60}"
CXX="${FUZZ_CXX:-clang++}"
mkdir -p "$OUT/obj"
SAN="-fsanitize=address,undefined -fno-sanitize-recover=all"
CXXFLAGS="-std=c++17 -O1 -g -fno-omit-frame-pointer -Wno-deprecated-declarations -I$ROOT -I/usr/include/eigen3 $(pkg-config --cflags libzip)"
LIBS="$(pkg-config --libs libzip) -lproj -lGeographicLib -lexiv2 -lfmt -ltinyxml2"
SOURCES="drone_io/xml_tree.cc drone_io/mission_format.cc drone_io/mission_mavlink.cc
  drone_io/mission_litchi.cc drone_io/mission_dji_kmz.cc drone_io/mission_kml_geojson.cc
  drone_io/geoid.cc drone_io/photo_metadata.cc scenes/georeference.cc scenes/flight_plan.cc
  scenes/camera.cc scenes/pose.cc base/atomic_file.cc base/option_check.cc base/number_parsing.cc"
OBJS=""
for src in $SOURCES; do
  obj="$OUT/obj/$(echo "$src" | tr / _).o"
  if [ ! -f "$obj" ] || [ "$ROOT/$src" -nt "$obj" ]; then
    $CXX $CXXFLAGS $SAN -fsanitize=fuzzer-no-link -c "$ROOT/$src" -o "$obj"
  fi
  OBJS="$OBJS $obj"
done
$CXX $CXXFLAGS $SAN "$ROOT/bench/fuzz/make_seeds.cc" $OBJS $LIBS -o "$OUT/make_seeds"
rm -rf "$OUT/seeds" && "$OUT/make_seeds" "$OUT/seeds"
# Seeds for the XML reader and the photo reader.
mkdir -p "$OUT/seeds/xml" "$OUT/seeds/photo"
cp "$OUT/seeds/kml/"*.kml "$OUT/seeds/xml/"
DJI_PHOTO="$ROOT/../shared/data/drone/turin_nadir/DJI_0010.JPG"
if [ -f "$DJI_PHOTO" ]; then
  # Metadata and the start of the image: enough for exiv2 to parse.
  head -c 65536 "$DJI_PHOTO" > "$OUT/seeds/photo/dji_head.jpg"
fi

total_crashes=0
for format in qgc wpl litchi dji kml geojson xml photo; do
  bin="$OUT/fuzz_$format"
  $CXX $CXXFLAGS $SAN -fsanitize=fuzzer -DAEROSCAN_FUZZ_FORMAT=$format \
    "$ROOT/bench/fuzz/fuzz_importer.cc" $OBJS $LIBS -o "$bin"
  corpus="$OUT/corpus/$format"
  mkdir -p "$corpus" "$OUT/crashes/$format"
  seeds="$OUT/seeds/$format"
  [ -d "$seeds" ] || seeds="$OUT/seeds/kml"
  log="$OUT/fuzz_$format.log"
  set +e
  "$bin" "$corpus" "$seeds" -max_total_time="$SECONDS_EACH" -max_len=65536 -rss_limit_mb=2048 \
    -artifact_prefix="$OUT/crashes/$format/" -print_final_stats=1 >"$log" 2>&1
  rc=$?
  set -e
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  crashes=$(find "$OUT/crashes/$format" -type f | wc -l)
  total_crashes=$((total_crashes + crashes))
  printf '%-8s %10s execs in %ss, exit %d, crashes %d\n' "$format" "$execs" "$SECONDS_EACH" "$rc" "$crashes"
done
echo "total crashes: $total_crashes (artifacts under $OUT/crashes, logs $OUT/fuzz_*.log)"
[ "$total_crashes" -eq 0 ]
