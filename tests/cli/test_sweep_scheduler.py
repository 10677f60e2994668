"""`granwave sweep --scheduler` against a `dask scheduler` and two `dask worker` processes on 127.0.0.1.

A worker killed while it runs a point loses that point only; running the sweep again runs it, and the
table is the one the points give when run here, in this process."""

import copy
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr

from granwave import sweep as S

SRC = str(Path(__file__).parents[2] / "src")
SWEEP = """
[base.assembly]
kind = "chain"
n = 12
[base.contact]
normal_stiffness = "6.4e6 N/m"
[[base.load]]
disks = [0]
peak = "1 N"
duration = "60 us"
[base.run]
duration = "4 ms"
dt = "1 us"
[base.record]
disks = "none"
energy_stride = 1000

[grid]
"load.0.peak" = ["1 N", "2 N"]
"contact.normal_damping" = ["0 N*s/m", "16 N*s/m"]

[measure]
contacts = { first = [0, 1], last = [10, 11] }
ratios = { through = ["last", "first"] }
front_speed = false
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def cluster(tmp_path, request):
    """A scheduler and two single-thread workers (no nanny: a killed worker stays dead), each its own process.

    The scheduler gives a point up at the first death of its worker (allowed-failures 0; dask's default
    retries it on another worker up to 3 times)."""
    from dask.distributed import Client

    dask = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")
    if dask is None:
        pytest.skip("no `dask` command (dask.distributed's CLI): pip install 'dask[distributed]'")
    port, dash = _free_port(), _free_port()
    env = os.environ | {"PYTHONPATH": SRC, "NUMBA_NUM_THREADS": "1",
                        "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"}
    logs = tmp_path / "logs"
    logs.mkdir()
    procs = []

    def start(name, *args):
        with open(logs / f"{name}.log", "w") as log:
            procs.append(subprocess.Popen([dask, *args], env=env, stdout=log, stderr=subprocess.STDOUT))
        return procs[-1]

    def stop():
        for p in procs:
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
    request.addfinalizer(stop)
    address = f"tcp://127.0.0.1:{port}"
    start("scheduler", "scheduler", "--host", "127.0.0.1", "--port", str(port), "--dashboard-address",
          f"127.0.0.1:{dash}", "--no-show")
    workers = {f"w{k}": start(f"w{k}", "worker", address, "--nthreads", "1", "--no-nanny", "--name", f"w{k}",
                              "--local-directory", str(tmp_path / f"w{k}")) for k in range(2)}
    client = Client(address, timeout=60)
    request.addfinalizer(client.close)
    client.wait_for_workers(2, timeout=60)
    return address, client, workers, env


def _sweep_cli(sweep, out, address, env):
    return subprocess.Popen([sys.executable, "-c", "from granwave.cli.main import app; app()", "sweep", str(sweep),
                             "--out", str(out), "--scheduler", address], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def test_a_killed_worker_loses_only_its_point_and_the_rerun_finishes_it(tmp_path, cluster):
    address, client, workers, env = cluster
    (tmp_path / "s.toml").write_text(SWEEP)
    out = tmp_path / "out"
    cli = _sweep_cli(tmp_path / "s.toml", out, address, env)
    # kill w0 a moment after it starts a point
    names = {}
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        info = client.scheduler_info(n_workers=-1)["workers"]
        names = {info[a]["name"]: a for a in info}
        busy = client.processing().get(names.get("w0"), ())
        if any(str(k).startswith("granwave-point-") for k in busy):
            break
        time.sleep(0.02)
    else:
        pytest.fail("w0 never started a point")
    time.sleep(0.2)
    workers["w0"].send_signal(signal.SIGKILL)
    text, _ = cli.communicate(timeout=120)
    assert cli.returncode == 1, text
    assert "1 point(s) lost with their dask worker" in text and "run the same sweep again" in text
    lost = xr.load_dataset(out / "table.nc", engine="h5netcdf")
    assert int((~lost["completed"].values).sum()) == 1 and len(json.loads(lost.attrs["lost"])) == 1
    # the dashboard line is the scheduler's own address, or says there is none (no bokeh where it runs)
    services = client.scheduler_info()["services"]
    line = next(ln for ln in text.splitlines() if ln.startswith("dask dashboard: "))
    want = (f"http://127.0.0.1:{services['dashboard']}/status" if "dashboard" in services
            else "none (install bokeh")
    assert line.removeprefix("dask dashboard: ").startswith(want), (line, services)

    again = _sweep_cli(tmp_path / "s.toml", out, address, env)
    text, _ = again.communicate(timeout=120)
    assert again.returncode == 0, text
    assert "4 points (1 run now, 3 already complete)" in text
    table = xr.load_dataset(out / "table.nc", engine="h5netcdf")
    assert table["completed"].values.all()

    # the same points run here, one by one in this process: the same table, number for number
    sw = S.load(tmp_path / "s.toml")
    folders = []
    for p in sw.points:
        data = copy.deepcopy(sw.base_data)
        for f, v in p["values"].items():
            S.set_field(data, f, v)
        folders.append(tmp_path / "local" / "points" / S.point_key(sw, p))
        S.run_point(data, str(tmp_path), sw.spec.measure.model_dump_json(), str(folders[-1]))
    xr.testing.assert_identical(table, S.gather(sw, folders))
    assert (table["peak_last"].values > 0.1 * table["peak_first"].values).all()          # the pulse ran through
