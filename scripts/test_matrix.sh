#!/usr/bin/env bash
# The test matrix behind `make test-all`: the suite from the built wheel (not an editable
# install) on every supported Python, once with only the core dependencies, and the
# installed command line on the paper's example.
#
#   scripts/test_matrix.sh                 # every stage
#   scripts/test_matrix.sh py3.12 core     # some stages
#
# Stages: py3.11 py3.12 py3.13 (wheel + dev extras, whole suite), core (Python 3.11, wheel
# + test tools only: tests needing an optional library skip), wheel (`chainedform
# reproduce` from the core install, run outside the checkout). Virtual environments live
# in .venvs/ and are reused; the wheel is rebuilt on every run.
set -uo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
ENVS=$ROOT/.venvs
export MPLBACKEND=Agg
export PIP_DISABLE_PIP_VERSION_CHECK=1

ALL_STAGES=(py3.11 py3.12 py3.13 core wheel)
STAGES=("$@")
[ ${#STAGES[@]} -eq 0 ] && STAGES=("${ALL_STAGES[@]}")
for s in "${STAGES[@]}"; do
    case " ${ALL_STAGES[*]} " in *" $s "*) ;; *) echo "unknown stage '$s'; stages: ${ALL_STAGES[*]}" >&2; exit 2 ;; esac
done

mkdir -p "$ENVS"
echo '*' > "$ENVS/.gitignore"   # the environments never reach version control

# An interpreter for version X.Y: pythonX.Y on PATH if it runs, else a pyenv install.
find_python() {
    local v=$1 candidate
    if command -v "python$v" > /dev/null 2>&1 && "python$v" -c '' > /dev/null 2>&1; then
        command -v "python$v"
        return 0
    fi
    for candidate in "${PYENV_ROOT:-$HOME/.pyenv}"/versions/"$v".*/bin/"python$v"; do
        if [ -x "$candidate" ]; then
            echo "$candidate"
            return 0
        fi
    done
    return 1
}

# make_env NAME VERSION: create .venvs/NAME with Python VERSION (reused when present).
make_env() {
    local name=$1 v=$2 python
    if [ ! -x "$ENVS/$name/bin/python" ]; then
        python=$(find_python "$v") || { echo "Python $v not found (install it, e.g. pyenv install $v)" >&2; return 1; }
        "$python" -m venv "$ENVS/$name" || return 1
    fi
}

# pip_in NAME ARGS...: pip in .venvs/NAME, output in .venvs/NAME.pip.log (shown on failure).
pip_in() {
    local name=$1
    shift
    if ! "$ENVS/$name/bin/python" -m pip install --quiet "$@" > "$ENVS/$name.pip.log" 2>&1; then
        cat "$ENVS/$name.pip.log" >&2
        return 1
    fi
}

WHEEL=
build_wheel() {
    [ -n "$WHEEL" ] && return 0
    make_env build 3.11 || return 1
    rm -rf "$ENVS/dist"
    if ! "$ENVS/build/bin/python" -m pip wheel --quiet --no-deps -w "$ENVS/dist" . > "$ENVS/build.log" 2>&1; then
        cat "$ENVS/build.log" >&2
        return 1
    fi
    WHEEL=$(ls "$ENVS"/dist/chainedform-*.whl)
    echo "built $(basename "$WHEEL")"
}

# install_wheel NAME EXTRAS: the fresh wheel with EXTRAS ("" for none), replacing any older build.
install_wheel() {
    local name=$1 extras=$2
    build_wheel || return 1
    pip_in "$name" "$WHEEL${extras:+[$extras]}" || return 1
    pip_in "$name" --force-reinstall --no-deps "$WHEEL"
}

# run_suite NAME: pytest from the checkout against the installed package.
run_suite() {
    local py=$ENVS/$1/bin/python
    # The package must come from site-packages, not from src/.
    "$py" -c 'import chainedform, sys; p = chainedform.__file__; print("chainedform from", p); sys.exit("src" in p.split("/"))' || return 1
    "$py" -m pytest -q -p no:cacheprovider
}

stage() {
    case $1 in
        py3.*)
            local v=${1#py}
            make_env "$1" "$v" && install_wheel "$1" dev && run_suite "$1" ;;
        core)
            make_env core 3.11 && install_wheel core test && run_suite core ;;
        wheel)
            make_env core 3.11 && install_wheel core "" || return 1
            local out
            out=$(mktemp -d)
            (cd "$out" && "$ENVS/core/bin/chainedform" reproduce --out paper_example.png) &&
                [ -s "$out/paper_example.png" ] && rm -rf "$out" ;;
    esac
}

declare -a SUMMARY
status=0
for s in "${STAGES[@]}"; do
    echo
    echo "==================== $s"
    start=$SECONDS
    if stage "$s"; then result=passed; else result=FAILED; status=1; fi
    SUMMARY+=("$(printf '%-8s %-7s %5d s' "$s" "$result" $((SECONDS - start)))")
done
echo
echo "==================== test matrix"
printf '%s\n' "${SUMMARY[@]}"
exit $status
