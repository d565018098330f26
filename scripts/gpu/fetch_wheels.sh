#!/usr/bin/env bash
# Download, on a machine that reaches PyPI, the wheels an offline GPU machine with torch lacks into
# .whl/ (git-ignored), for CPython 3.12 / manylinux x86_64. Idempotent: pip skips files already in
# .whl/. Versions pin what .venv holds. run.sh installs them with --no-deps (see README.md).
set -euo pipefail
cd "$(dirname "$0")/../.."
mkdir -p .whl
PKGS=(
  torchrl==0.14.1 tensordict==0.14.3 hydra-core==1.3.8 omegaconf==2.3.1
  cloudpickle==3.1.3 hoptorch==0.1.4 pyvers==0.2.3 importlib_metadata==10.2.0
  lazy-importer==0.1.0 zipp==4.1.2 orjson==3.13.0 packaging==26.4
)
for p in "${PKGS[@]}"; do
  python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
    --platform manylinux_2_28_x86_64 --platform manylinux_2_17_x86_64 --platform manylinux2014_x86_64 \
    -d .whl "$p"
done
# antlr4-python3-runtime 4.9.3 (omegaconf/hydra pin it) is published as an sdist only: build a
# pure-python wheel here.
if ! ls .whl/antlr4_python3_runtime-4.9.3-*.whl >/dev/null 2>&1; then
  python3 -m pip wheel -q --no-deps --no-build-isolation antlr4-python3-runtime==4.9.3 -w .whl \
    || python3 -m pip wheel -q --no-deps antlr4-python3-runtime==4.9.3 -w .whl
fi
rm -f .whl/*.tar.gz
ls -la .whl
du -ch .whl/*.whl | tail -1
