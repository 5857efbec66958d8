# Sourced by the scripts (and called through scripts/python by the tests): the one place that
# defines dembreak's Python. It is the virtual environment $DEMBREAK_VENV (default
# <repo>/.venv, git-ignored), made by scripts/setup.sh from scripts/requirements.txt; the
# system Python is never installed into.
DEMBREAK_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
DEMBREAK_VENV=${DEMBREAK_VENV:-$DEMBREAK_ROOT/.venv}
DEMBREAK_PYTHON=$DEMBREAK_VENV/bin/python
export DEMBREAK_VENV
