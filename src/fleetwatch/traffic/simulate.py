"""Run SUMO over a study's warm-up and horizon, with a progress bar on simulated time.

The SUMO command line is built in one place (:func:`sumo_command`) so the settings that
shape the traffic are documented once (``docs/traffic.md``). The recording is SUMO's
own ``edgeData`` (mean data per edge and interval), written from the end of the
warm-up; :mod:`fleetwatch.traffic.record` turns it into ``traffic.parquet``.
"""

from __future__ import annotations

import os
import re
import subprocess
import tempfile
import time
from pathlib import Path

from fleetwatch.traffic._sumo import TrafficError, tool_path
from fleetwatch.traffic.settings import TrafficParams

__all__ = ["EDGEDATA_FILE", "run_sumo", "sumo_command", "write_recording_config"]

EDGEDATA_FILE = "edgedata.xml"
_STEP = re.compile(rb"Step #(\d+(?:\.\d+)?)")


def write_recording_config(folder: Path, params: TrafficParams) -> Path:
    """Write the SUMO additional file that records ``edgeData`` every interval."""
    begin = params.warmup_s
    end = params.warmup_s + params.n_intervals * params.interval_s
    path = folder / "recording.add.xml"
    path.write_text(
        '<?xml version="1.0" encoding="UTF-8"?>\n<additional>\n'
        f'    <edgeData id="fleetwatch" period="{params.interval_s:g}" begin="{begin:g}" end="{end:g}" '
        f'file="{EDGEDATA_FILE}" excludeEmpty="true"/>\n</additional>\n',
        encoding="utf-8",
    )
    return path


def sumo_command(net_file: Path, trips_file: Path, additional: Path, params: TrafficParams) -> list[str]:
    """The ``sumo`` command line of a study (SUMO time 0 = drone time ``−warmup_s``)."""
    end = params.warmup_s + params.n_intervals * params.interval_s
    cmd = [
        str(tool_path("sumo")),
        "--net-file",
        str(net_file),
        "--route-files",
        str(trips_file),
        "--additional-files",
        str(additional),
        "--begin",
        "0",
        "--end",
        f"{end:g}",
        "--seed",
        str(int(params.seed)),
        "--time-to-teleport",
        f"{params.time_to_teleport_s:g}",
        # A trip whose route cannot be found is dropped, not a failed run.
        "--ignore-route-errors",
        "true",
        "--no-warnings",
        "true",
        "--step-log.period",
        "60",
        "--duration-log.statistics",
        "true",
    ]
    if params.mesosim:
        # Junction control makes queues form at crossings; without it meso cars only
        # meet congestion inside edges and the city runs nearly at free flow.
        cmd += ["--mesosim", "true", "--meso-junction-control", "true"]
    return cmd


def run_sumo(
    net_file: Path,
    trips_file: Path,
    folder: Path,
    params: TrafficParams,
    *,
    progress: bool = False,
) -> tuple[Path, float, str]:
    """Run SUMO; return the ``edgeData`` file, the wall time (s) and SUMO's end-of-run summary.

    Parameters
    ----------
    net_file, trips_file
        The network and the trips.
    folder
        Working folder (receives the recording and ``sumo.log``).
    params
        Study parameters.
    progress
        Show a tqdm bar of simulated time on stderr.

    Raises
    ------
    TrafficError
        SUMO exits with an error.
    """
    additional = write_recording_config(folder, params)
    cmd = sumo_command(net_file, trips_file, additional, params)
    total = params.warmup_s + params.n_intervals * params.interval_s
    from tqdm import tqdm

    bar = tqdm(total=round(total), unit="sim s", desc="SUMO", disable=not progress, leave=False)
    t0 = time.perf_counter()
    with (
        tempfile.TemporaryFile() as err,
        subprocess.Popen(cmd, cwd=folder, stdout=subprocess.PIPE, stderr=err) as proc,
    ):
        assert proc.stdout is not None
        out = bytearray()
        done = 0
        fd = proc.stdout.fileno()
        while chunk := os.read(fd, 65536):
            out += chunk
            steps = _STEP.findall(bytes(out[-4096:]))
            if steps:
                now = min(round(float(steps[-1])), round(total))
                bar.update(now - done)
                done = now
        rc = proc.wait()
        err.seek(0)
        err_text = err.read().decode("utf-8", "replace")
    wall = time.perf_counter() - t0
    bar.update(round(total) - done)
    bar.close()
    text = out.decode("utf-8", "replace")
    (folder / "sumo.log").write_text(text + err_text, encoding="utf-8")
    if rc != 0:
        lines = [ln for ln in err_text.splitlines() if ln.strip()] or ["no message"]
        raise TrafficError(f"sumo failed (exit {rc}): {lines[-1].strip()}")
    summary = text[text.find("Performance:") :].strip() if "Performance:" in text else ""
    edgedata = folder / EDGEDATA_FILE
    if not edgedata.is_file():
        raise TrafficError(f"sumo wrote no {EDGEDATA_FILE} in {folder}; see {folder / 'sumo.log'}")
    return edgedata, wall, summary
