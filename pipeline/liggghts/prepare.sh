# Sourced from the repository root by pipeline/bench-vs-liggghts.sh and
# pipeline/check-vs-liggghts.sh: installs Debian's liggghts and openmpi-bin with apt if they are
# missing, sets `bin` to the dragnet binary to run ($DRAGNET_BIN, else this checkout's, built)
# and `work` to a scratch folder removed on exit.
command -v liggghts > /dev/null || apt-get install -y -qq --no-install-recommends liggghts openmpi-bin > /dev/null
if [ -n "${DRAGNET_BIN:-}" ]; then
  bin=$DRAGNET_BIN
else
  cargo build --release --quiet
  bin=target/release/dragnet
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
