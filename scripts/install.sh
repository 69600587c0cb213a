#!/usr/bin/env bash
# Install what railvti needs, idempotently: Debian packages (SuiteSparse headers,
# OpenBLAS), a virtual environment .venv and the package in editable mode with
# a scikit-sparse release that compiles against the system's SuiteSparse.
set -euo pipefail
cd "$(dirname "$0")/.."
STAMP=.venv/.railvti-installed
PY=${PYTHON:-python3}

if [[ -f $STAMP && $STAMP -nt pyproject.toml && $STAMP -nt scripts/install.sh ]]; then
    exit 0
fi

need_pkgs=()
header=""
for h in /usr/include/suitesparse/cholmod.h /usr/local/include/suitesparse/cholmod.h \
         /opt/homebrew/include/suitesparse/cholmod.h; do
    [[ -f $h ]] && header=$h && break
done
[[ -z $header ]] && need_pkgs+=(libsuitesparse-dev)
if command -v dpkg >/dev/null 2>&1 && ! dpkg -s libopenblas0-pthread >/dev/null 2>&1; then
    need_pkgs+=(libopenblas0-pthread)
fi
if (( ${#need_pkgs[@]} )); then
    if command -v apt-get >/dev/null 2>&1 && [[ $(id -u) == 0 ]]; then
        echo "installing Debian packages: ${need_pkgs[*]}" >&2
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need_pkgs[@]}" >/dev/null
    else
        echo "railvti needs SuiteSparse (CHOLMOD) and OpenBLAS:" >&2
        echo "  Debian/Ubuntu: sudo apt-get install libsuitesparse-dev libopenblas0-pthread" >&2
        echo "  macOS:         brew install suite-sparse openblas" >&2
        echo "continuing; railvti falls back to SuperLU without scikit-sparse" >&2
    fi
fi

[[ -x .venv/bin/python ]] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -e ".[dev,viz]"

# The cholmod extra (pyproject.toml), with the scikit-sparse release this SuiteSparse
# builds: 0.5 needs SuiteSparse >= 7 (cholmod_common.nsbounds_hit); 0.4.16 is the last
# release that builds against SuiteSparse 5.x/6.x.
ss_major=0
for cfg in /usr/include/suitesparse/SuiteSparse_config.h \
           /usr/local/include/suitesparse/SuiteSparse_config.h \
           /opt/homebrew/include/suitesparse/SuiteSparse_config.h; do
    if [[ -f $cfg ]]; then
        ss_major=$(awk '/#define SUITESPARSE_MAIN_VERSION/ {print $3; exit}' "$cfg")
        break
    fi
done
if [[ $ss_major -ge 7 ]]; then spec="scikit-sparse>=0.5"; else spec="scikit-sparse==0.4.16"; fi
if [[ $ss_major -gt 0 ]]; then
    if ! .venv/bin/python -c "import sksparse.cholmod" 2>/dev/null; then
        echo "building $spec against SuiteSparse $ss_major.x" >&2
        .venv/bin/python -m pip install -q -e ".[cholmod]" "$spec" || \
            echo "warning: $spec did not build; railvti will use SuperLU" >&2
    fi
fi
touch "$STAMP"
