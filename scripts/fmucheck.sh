#!/usr/bin/env bash
# By-hand check of the packaged FMUs with the FMI Compliance Checker (fmuCheck,
# github.com/modelica-tools/FMUComplianceChecker, built on the FMI Library, FMIL,
# github.com/modelon-community/fmi-library). Neither ships with this repository and neither is
# downloaded here: give a built checker or the two source trees (git checkouts or unpacked
# archives; the checker's CMakeLists pins FMIL 2.0.3).
#
#   bash scripts/fmucheck.sh --bin /path/to/fmuCheck.linux64 [FMU ...]
#   bash scripts/fmucheck.sh --checker-src DIR --fmil-src DIR [--build-dir DIR] [FMU ...]
#
# The build copies both trees into the build directory (FMIL where the checker expects it,
# <checker>/FMIL), replaces the git download of the checker's ExternalProject by "no download"
# in that copy, and builds with cmake and the C compiler (`apt-get install cmake gcc make`);
# it needs no network. Default FMUs: fmus/DieselAirPath.fmu and fmus/AirPathFTC.fmu.
#
# Each FMU is run twice with logging on (-l 5: verbose, the FMU's own log included), 10 ms
# communication steps for 10 s: once with the inputs at their start values, once driven by the
# stimuli of its reference results (extra/org.fmi-standard.fmi-ls-ref/<model>_in.csv). The
# script fails when the checker exits non-zero or its log holds any WARNING, ERROR or FATAL line
# (the checker's and FMIL's own, and those the FMU logged), or its summary counts any.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="" checker_src="" fmil_src="" build_dir="${TMPDIR:-/tmp}/fmucheck-build"
fmus=()
while (($#)); do
    case "$1" in
    --bin) bin="$2"; shift 2 ;;
    --checker-src) checker_src="$2"; shift 2 ;;
    --fmil-src) fmil_src="$2"; shift 2 ;;
    --build-dir) build_dir="$2"; shift 2 ;;
    -h | --help) sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fmucheck.sh: unknown option $1" >&2; exit 2 ;;
    *) fmus+=("$1"); shift ;;
    esac
done
((${#fmus[@]})) || fmus=("$here/fmus/DieselAirPath.fmu" "$here/fmus/AirPathFTC.fmu")

if [[ -z "$bin" ]]; then
    if [[ -z "$checker_src" || -z "$fmil_src" ]]; then
        echo "fmucheck.sh: give --bin FILE, or --checker-src DIR and --fmil-src DIR (see --help)" >&2
        exit 2
    fi
    [[ -f "$checker_src/CMakeLists.txt" && -f "$fmil_src/CMakeLists.txt" ]] || {
        echo "fmucheck.sh: $checker_src or $fmil_src is not a CMake source tree" >&2
        exit 2
    }
    command -v cmake >/dev/null || { echo "fmucheck.sh: cmake is missing (apt-get install cmake)" >&2; exit 2; }
    src="$build_dir/src"
    rm -rf "$src"
    mkdir -p "$build_dir/build"
    cp -r "$checker_src" "$src"
    rm -rf "$src/FMIL"
    cp -r "$fmil_src" "$src/FMIL"
    # the sources are here already: no git clone of FMIL at build time
    sed -i -e 's|^\([[:space:]]*\)GIT_REPOSITORY .*|\1DOWNLOAD_COMMAND ""|' \
        -e 's|^\([[:space:]]*\)GIT_TAG .*|\1UPDATE_COMMAND ""|' "$src/CMakeLists.txt"
    if grep -q 'GIT_REPOSITORY\|URL ' "$src/CMakeLists.txt"; then
        echo "fmucheck.sh: the checker's CMakeLists.txt still downloads something" >&2
        exit 1
    fi
    # -fcommon: FMIL 2.0.x defines some globals in headers, which gcc >= 10 refuses by default
    (cd "$build_dir/build" &&
        cmake "$src" -Wno-dev -DCMAKE_BUILD_TYPE=Release -DFMUCHK_INSTALL_PREFIX="$build_dir/install" \
            -DCMAKE_C_FLAGS=-fcommon >"$build_dir/cmake.log" 2>&1 &&
        make -j"$(nproc)" install >"$build_dir/make.log" 2>&1) || {
        echo "fmucheck.sh: the build failed; see $build_dir/cmake.log and $build_dir/make.log" >&2
        exit 1
    }
    bin="$(ls "$build_dir"/install/fmuCheck.* | head -n 1)"
fi
[[ -x "$bin" ]] || { echo "fmucheck.sh: $bin is not an executable" >&2; exit 2; }
"$bin" -v 2>&1 | head -n 1 || true

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fail=0
for fmu in "${fmus[@]}"; do
    name="$(basename "$fmu" .fmu)"
    stim="extra/org.fmi-standard.fmi-ls-ref/${name}_in.csv"
    runs=("start values|")
    if unzip -p "$fmu" "$stim" >"$work/${name}_in.csv" 2>/dev/null && [[ -s "$work/${name}_in.csv" ]]; then
        runs+=("reference stimuli|$work/${name}_in.csv")
    fi
    for run in "${runs[@]}"; do
        label="${run%%|*}" input="${run#*|}"
        log="$work/$name.log"
        args=(-h 0.01 -s 10 -l 5 -t "$work" -o "$work/$name.csv" -e "$log")
        [[ -n "$input" ]] && args+=(-i "$input")
        rc=0
        "$bin" "${args[@]}" "$fmu" >"$work/$name.stdout" 2>&1 || rc=$?
        issues="$(grep -E '\[(WARNING|ERROR|FATAL)\]|FMU status:(Warning|Discard|Error|Fatal)' "$log" || true)"
        summary="$(sed -n '/^FMU check summary:/,$p' "$log" | tr -s '\t\n' '  ')"
        counts="$(sed -n '/^FMU check summary:/,$p' "$log" | grep -Eo '^[[:space:]]*[0-9]+' | tr -d ' \t' | sort -u)"
        echo "$name ($label): exit $rc; $summary"
        if [[ "$rc" != 0 || -n "$issues" || "$counts" != "0" ]]; then
            fail=1
            [[ -n "$issues" ]] && echo "$issues" | sed 's/^/    /'
            [[ -s "$log" ]] || sed 's/^/    /' "$work/$name.stdout"
        fi
    done
done
if ((fail)); then
    echo "fmucheck.sh: FAILED" >&2
    exit 1
fi
echo "fmucheck.sh: every run clean (0 warnings, 0 errors)"
