#!/usr/bin/env bash
# Print the environment the test suite runs in: the Python (version, executable, and whether it is a
# venv, a conda env or the system Python), the versions of the Python packages the suite leans on,
# and the system tools some tests use. Informational only: it never fails, a missing tool prints
# "not installed". .ci/run calls it between the install and the tests.
set -u

echo "== environment under test"
if ! command -v python >/dev/null 2>&1; then
    echo "python      not installed (no python on PATH)"
else
python - <<'EOF' || echo "python      cannot run"
import importlib.metadata as metadata
import os
import sys

if sys.prefix != sys.base_prefix:
    kind = f"venv (base {sys.base_prefix})"
elif os.path.isdir(os.path.join(sys.prefix, "conda-meta")):
    kind = f"conda env ({os.environ.get('CONDA_DEFAULT_ENV') or sys.prefix})"
else:
    kind = "system Python (neither a venv nor a conda env)"
print(f"python      {sys.version.split()[0]} at {sys.executable}")
print(f"            {kind}")
for name in ("arcsmm", "lupa", "mcap", "lz4", "zstandard", "pytest", "hypothesis"):
    try:
        version = metadata.version(name)
    except metadata.PackageNotFoundError:
        version = "not installed"
    print(f"{name:<11} {version}")
EOF
fi

tool() {  # tool NAME COMMAND...: the first line the command prints (stdout first), or "not installed"
    local name=$1
    shift
    if command -v "$1" >/dev/null 2>&1; then
        local out
        out=$(timeout 20 "$@" 2>/dev/null | head -n 1) || true
        [ -n "$out" ] || out=$(timeout 20 "$@" 2>&1 | head -n 1) || true
        printf '%-11s %s\n' "$name" "${out:-installed (no version printed)}"
    else
        printf '%-11s %s\n' "$name" "not installed"
    fi
}
tool luacheck luacheck --version
tool node node --version
tool npm npm --version
tool chromium chromium --version
echo "=="
exit 0
