"""Static checks of the whole workspace, counted with the other tests: ruff (config: ruff.toml)
over every Python file, and mypy (config: mypy.ini) over the ROS-free cores, i.e. every package
module that imports neither rclpy nor a ROS message package (the functional core the nodes,
batch tools and benchmarks share)."""
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROS_IMPORT = re.compile(r'^\s*(from|import)\s+(rclpy|rcl_interfaces|\w+_msgs)\b', re.M)


def ros_free_modules() -> list[Path]:
    out = []
    for path in sorted(ROOT.glob('src/*/*/*.py')) + sorted(ROOT.glob('src/*/*/*/*.py')):
        pkg_dir = next((p for p in path.parents if p.parent.parent == ROOT / 'src'), None)
        if pkg_dir is None or pkg_dir.name != pkg_dir.parent.name:   # src/<pkg>/<pkg>/... only
            continue
        if not ROS_IMPORT.search(path.read_text()):
            out.append(path)
    return out


def test_ruff_is_clean():
    r = subprocess.run([sys.executable, '-m', 'ruff', 'check', '--no-cache', '.'], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr


def test_the_ros_free_cores_are_found():
    names = {p.stem for p in ros_free_modules()}
    assert {'sawp', 'cwt', 'rules', 'fusion', 'localizer', 'nmea', 'fe_model'} <= names
    assert not names & {'localizer_node', 'detector_node', 'gps_node', 'sim_bridge_node'}


def test_mypy_is_clean_on_the_ros_free_cores():
    files = [str(p.relative_to(ROOT)) for p in ros_free_modules()]
    r = subprocess.run([sys.executable, '-m', 'mypy', '--config-file', 'mypy.ini', *files], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
