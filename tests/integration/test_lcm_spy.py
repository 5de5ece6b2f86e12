"""lcm-spy with the project's types, as a person would use it: under Xvfb,
lcm-spy started with the classpath of `make spy` while a real-time run of the
two-link arm is in progress; a screenshot of the screen is kept in
build/test-output/lcm_spy/, and lcm-spy's own channel table (read out of its
window by tests/integration/spy/SpyProbe.java, no OCR) must list the run's
channels with their LCM type names."""
import os
import shutil
import struct
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import scenario

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("RCS_BUILD", ROOT / "build"))
OUT = BUILD / "test-output" / "lcm_spy"
SPY = BUILD / "spy"
CLASSPATH = ":".join(["/usr/share/java/lcm.jar", "/usr/share/java/jchart2d.jar", str(SPY / "rcs_lcmtypes.jar"),
                      str(SPY / "spy_probe.jar")])
EXPECTED = {"ARM_STATE": "arm_state_t", "ARM_TRUTH": "arm_state_t", "ARM_COMMAND": "arm_command_t",
            "ARM_SETPOINT": "arm_setpoint_t", "CTRL_STATUS": "controller_status_t",
            "CTRL_CONFIG": "param_set_t", "PLANT_CONFIG": "param_set_t", "SIM_STATUS": "sim_status_t"}


def xwd_to_rgb(data):
    """An XWD screen dump (ZPixmap, 24/32 bits per pixel) as an (h, w, 3) uint8 array."""
    h = struct.unpack(">25I", data[:100])
    header_size, fmt, depth, width, height = h[0], h[2], h[3], h[4], h[5]
    byte_order, bpp, bytes_per_line, ncolors = h[7], h[11], h[12], h[19]
    assert fmt == 2 and bpp == 32 and depth == 24, (fmt, bpp, depth)
    start = header_size + 12 * ncolors
    px = np.frombuffer(data[start:start + bytes_per_line * height], dtype=np.uint8).reshape(height, bytes_per_line)
    px = px[:, :width * 4].reshape(height, width, 4)
    return px[:, :, [2, 1, 0]] if byte_order == 0 else px[:, :, [1, 2, 3]]


def free_display():
    for n in range(90, 200):
        if not Path(f"/tmp/.X11-unix/X{n}").exists() and not Path(f"/tmp/.X{n}-lock").exists():
            return n
    pytest.fail("no free X display number")


def table(probe):
    """Asks SpyProbe for lcm-spy's table: {channel: type} and the window titles."""
    probe.stdin.write("dump\n")
    probe.stdin.flush()
    rows, windows, cols = [], [], None
    for line in probe.stdout:
        parts = line.rstrip("\n").split("\t")
        if parts[0] == "SPY-END":
            break
        if parts[0] == "SPY-WINDOW":
            windows.append(parts[1])
        elif parts[0] == "SPY-COLUMNS":
            cols = parts[1:]
        elif parts[0] == "SPY-ROW" and cols:
            rows.append(dict(zip(cols, parts[1:])))
    return rows, windows, cols


def test_lcm_spy_lists_the_runs_channels_with_their_types(tmp_path):
    for tool in ("Xvfb", "xwd", "java"):
        assert shutil.which(tool), f"{tool} is missing (make deps installs it)"
    assert (SPY / "rcs_lcmtypes.jar").exists() and (SPY / "spy_probe.jar").exists(), "run make spy-jar"
    OUT.mkdir(parents=True, exist_ok=True)
    disp = free_display()
    xvfb = subprocess.Popen(["Xvfb", f":{disp}", "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = scenario.lcm_url()
    env = dict(os.environ, DISPLAY=f":{disp}")
    probe = None
    try:
        deadline = time.monotonic() + 10
        while not Path(f"/tmp/.X11-unix/X{disp}").exists():
            assert time.monotonic() < deadline and xvfb.poll() is None, "Xvfb did not start"
            time.sleep(0.1)
        probe = subprocess.Popen(["java", "-Djava.net.preferIPv4Stack=true", "-cp", CLASSPATH, "SpyProbe",
                                  f"--lcm-url={url}"], env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True)
        found = None
        for line in probe.stdout:  # lcm-spy reports the types it found on its classpath
            if line.startswith("Found") and "LCM types" in line:
                found = int(line.split()[1])
                break
        assert found == len(list((ROOT / "lcmtypes").glob("*.lcm"))), f"lcm-spy found {found} types"
        result = {}
        run = threading.Thread(target=lambda: result.update(scenario.run_scenario(
            tmp_path / "spy.lcmlog", "arm2_pi_sat", build=str(BUILD), duration_s=7.0, clock="realtime", url=url)))
        run.start()
        # While the run is in progress (7 s at 1 kHz): wait until lcm-spy lists
        # every channel (CTRL_CONFIG comes at 1 Hz) and its rates (computed once
        # a second), then take the screenshot.
        deadline = time.monotonic() + 6.0
        while time.monotonic() < deadline:
            rows, _, _ = table(probe)
            hz = {r.get("Channel"): r.get("Hz", "") for r in rows}
            if set(EXPECTED) <= set(hz) and float(hz["ARM_STATE"] or 0) > 100:
                break
            time.sleep(0.3)
        shot = subprocess.run(["xwd", "-root", "-silent", "-display", f":{disp}"], capture_output=True, timeout=30)
        rows, windows, cols = table(probe)
        assert run.is_alive(), "the run ended before the screenshot"
        # Double-click the ARM_STATE row, as a person would, to open its decoded fields.
        row = [r.get("Channel") for r in rows].index("ARM_STATE") if rows else 0
        subprocess.run(["xdotool", "mousemove", "60", str(27 + 16 * row), "click", "--repeat", "2", "--delay", "80",
                        "1"], env=env, capture_output=True, timeout=10)
        time.sleep(1.0)
        fields = subprocess.run(["xwd", "-root", "-silent", "-display", f":{disp}"], capture_output=True, timeout=30)
        _, windows2, _ = table(probe)
        run.join(timeout=60)
        assert shot.returncode == 0, shot.stderr
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.image
        rgb = xwd_to_rgb(shot.stdout)
        matplotlib.image.imsave(OUT / "lcm_spy.png", rgb)
        matplotlib.image.imsave(OUT / "lcm_spy_arm_state.png", xwd_to_rgb(fields.stdout))
        assert any("ARM_STATE" in w for w in windows2), windows2  # the viewer of ARM_STATE's fields opened
        # The window is drawn (not a blank screen) and titled as lcm-spy's.
        assert any("LCM Spy" in w for w in windows), windows
        assert rgb.reshape(-1, 3).std(axis=0).max() > 10, "the screenshot is blank"
        listed = {r.get("Channel"): r.get("Type") for r in rows}
        assert "Channel" in cols and "Type" in cols, cols
        for ch, typ in EXPECTED.items():
            assert listed.get(ch) == typ, (ch, listed)
        hz = {r["Channel"]: r.get("Hz", "") for r in rows}
        assert float(hz["ARM_STATE"] or 0) > 100, hz  # live at ~1 kHz while the run goes on
        (OUT / "table.txt").write_text("\n".join("\t".join(r.get(c, "") for c in cols) for r in rows) + "\n")
        assert result.get("sim_rc") == 0, result.get("sim_stderr")
    finally:
        if probe and probe.poll() is None:
            try:
                probe.stdin.write("quit\n")
                probe.stdin.flush()
                probe.wait(timeout=5)
            except Exception:  # noqa: BLE001
                probe.kill()
        xvfb.terminate()
        xvfb.wait(timeout=10)
