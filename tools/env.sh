# Source me: the venv (embedded ROS 2 from PyPI) or /opt/ros/jazzy, then the workspace overlay.
# Tests, benchmarks and the demo stay on this machine (docs/design.md, "Isolation").
_aba_u=$(set -o | awk '$1=="nounset"{print $2}'); set +u   # ROS setup scripts read unset variables
_aba_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
if [ -f "$_aba_root/.venv/bin/activate" ]; then
  # shellcheck disable=SC1091
  source "$_aba_root/.venv/bin/activate"
elif [ -f /opt/ros/jazzy/setup.bash ]; then
  # shellcheck disable=SC1091
  source /opt/ros/jazzy/setup.bash
fi
# shellcheck disable=SC1091
source "$_aba_root/install/setup.bash"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-$(( ($$ % 90) + 1 ))}
[ "$_aba_u" = on ] && set -u
unset _aba_root _aba_u
