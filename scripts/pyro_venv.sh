# Sourced by the comparison scripts: Pyro in a throwaway virtualenv under $WORK (default
# /tmp/cardespot-pyro; delete it to reinstall), with the versions pinned here (the newest torch
# breaks Pyro 1.9); pip needs to reach PyPI. Sets `py` to its python.
work=${WORK:-/tmp/cardespot-pyro}
torch_version=2.15.0
pyro_version=1.9.2
if [ ! -f "$work/.installed" ]; then
  rm -rf "$work" && python3 -m venv "$work"
  "$work/bin/pip" install -q "torch==$torch_version" "pyro-ppl==$pyro_version" >"$work/pip.log" 2>&1 \
    || { echo "pip install failed: see $work/pip.log" >&2; exit 1; }
  touch "$work/.installed"
fi
py="$work/bin/python"
echo "pyro: $("$py" -c 'import torch, pyro; print("torch", torch.__version__, "pyro", pyro.__version__)')" >&2
