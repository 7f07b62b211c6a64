#!/usr/bin/env bash
# Create a virtual environment with Python >= 3.12 (the dolfinx wheel needs it).
# Looks on PATH first, then in pyenv's installed versions.
set -euo pipefail
venv=${1:-.venv}
ok() { "$1" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 12) else 1)' >/dev/null 2>&1; }
py=""
for cand in python3.13 python3.12 python3; do
  if command -v "$cand" >/dev/null 2>&1 && ok "$cand"; then py=$(command -v "$cand"); break; fi
done
if [ -z "$py" ] && command -v pyenv >/dev/null 2>&1; then
  root=$(pyenv root)
  # prefer 3.12 (the version the pins are tested with), then anything newer
  for v in $(ls -1 "$root/versions" 2>/dev/null | grep '^3\.12' | sort -V -r) \
           $(ls -1 "$root/versions" 2>/dev/null | sort -V -r); do
    for exe in "$root/versions/$v/bin/python3"; do
      if [ -x "$exe" ] && ok "$exe"; then py=$exe; break 2; fi
    done
  done
fi
if [ -z "$py" ]; then
  echo "rheo needs Python >= 3.12 (the dolfinx wheel does not support older versions); install one (e.g. 'pyenv install 3.12') and retry." >&2
  exit 1
fi
if [ -x "$venv/bin/python" ] && ok "$venv/bin/python"; then exit 0; fi
echo "creating $venv with $py"
"$py" -m venv "$venv"
