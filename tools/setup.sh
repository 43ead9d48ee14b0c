# Sourced by tools/run and tools/test: installs what a fresh machine lacks.
#  - libclang-dev (bindgen, used by fmi-sys) via apt;
#  - python3-venv via apt if `python3 -m venv` cannot create an environment;
#  - .venv/ with fmpy, pytest, numpy (tests/python/requirements.txt) via pip;
#  - the FMU binaries' tool chains: cargo-zigbuild and ziglang (glibc 2.17 linux64 builds) via
#    pip into the venv, the x86_64-pc-windows-gnu Rust target via rustup, mingw-w64's gcc (the
#    win64 linker) via apt; wine64 via apt to run the win64 DLL in a test (skipped without it).
# Everything is skipped when already present, so a second run costs nothing.

apt_install() {
    local sudo=""
    if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
    if ! command -v apt-get >/dev/null 2>&1; then
        echo "setup: please install $* with your package manager (no apt-get here)" >&2
        return 1
    fi
    echo "setup: installing $* (apt)"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "$@" >/dev/null
}

ensure_prerequisites() {
    if command -v dpkg >/dev/null 2>&1 && ! dpkg -s libclang-dev >/dev/null 2>&1 \
        && [ -z "${LIBCLANG_PATH:-}" ]; then
        apt_install libclang-dev
    fi
    local venv="${RAILCOSIM_VENV:-$PWD/.venv}"
    if [ ! -x "$venv/bin/python" ]; then
        if ! python3 -m venv "$venv" >/dev/null 2>&1; then
            rm -rf "$venv"
            local pyver
            pyver=$(python3 -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')
            apt_install python3-venv "python${pyver}-venv" || apt_install python3-venv
            python3 -m venv "$venv"
        fi
    fi
    if ! "$venv/bin/python" -c "import fmpy, pytest, numpy" >/dev/null 2>&1; then
        echo "setup: installing fmpy, pytest, numpy into $venv (pip)"
        "$venv/bin/python" -m pip install -q --upgrade pip >/dev/null
        "$venv/bin/python" -m pip install -q -r tests/python/requirements.txt
    fi
    if [ ! -x "$venv/bin/cargo-zigbuild" ] || ! "$venv/bin/python" -c "import ziglang" >/dev/null 2>&1; then
        echo "setup: installing cargo-zigbuild, ziglang into $venv (pip)"
        "$venv/bin/python" -m pip install -q cargo-zigbuild ziglang
    fi
    if command -v rustup >/dev/null 2>&1 \
        && ! rustup target list --installed 2>/dev/null | grep -qx x86_64-pc-windows-gnu; then
        echo "setup: adding the Rust target x86_64-pc-windows-gnu (rustup)"
        rustup target add x86_64-pc-windows-gnu
    fi
    local missing=()
    command -v x86_64-w64-mingw32-gcc >/dev/null 2>&1 || missing+=(gcc-mingw-w64-x86-64)
    command -v wine >/dev/null 2>&1 || command -v wine64 >/dev/null 2>&1 || missing+=(wine64)
    if [ ${#missing[@]} -gt 0 ]; then
        apt_install "${missing[@]}"
    fi
    PYTHON="$venv/bin/python"
    export PYTHON
    export RAILCOSIM_VENV="$venv"
}
