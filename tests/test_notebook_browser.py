"""The notebook view in a real browser: JupyterLab on ``examples/tour.ipynb``, headless
Chromium through Playwright (Debian's ``chromium``: Playwright cannot download its own here).
Runs the cells, drags on the widget's image, and checks that the image changed, that the
kernel's ``view.scene.camera`` moved as the orbit moves it, and that the scene it saves
renders to the view's pixels from the CLI. About 15 s here. Checked with Playwright 1.65
and Debian's chromium 156 (which Debian updates on its own schedule).

``PHONGVIEW_WIDGET_SCREENSHOT=docs/notebook-widget.png`` also writes the widget's screenshot
there (the README's).
"""

from __future__ import annotations

import importlib.util
import io
import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parent.parent
missing = [m for m in ("playwright", "jupyterlab", "jupyter_rfb", "jupyter_client")
           if importlib.util.find_spec(m) is None] + (["chromium"] if not shutil.which("chromium")
                                                      else [])
if missing and os.environ.get("CI"):
    raise RuntimeError(f"CI must install {missing} (.ci/run and the test extra do)")
pytestmark = pytest.mark.skipif(bool(missing), reason=f"needs {', '.join(missing)}")

TIMEOUT_MS = 60_000
KERNEL = "jupyterapp.shell.currentWidget?.sessionContext?.session?.kernel"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture()
def lab(tmp_path):
    """A JupyterLab server on a folder holding the tour notebook: (base URL, folders)."""
    folder = tmp_path / "nb"
    folder.mkdir()
    shutil.copy(ROOT / "examples" / "tour.ipynb", folder / "tour.ipynb")
    news = tmp_path / "settings" / "@jupyterlab" / "apputils-extension"
    news.mkdir(parents=True)  # no "news?" toast over the widget
    (news / "notification.jupyterlab-settings").write_text(json.dumps({"fetchNews": "false"}))
    env = {**os.environ, "JUPYTER_RUNTIME_DIR": str(tmp_path / "runtime"),
           "JUPYTER_CONFIG_DIR": str(tmp_path / "config"),
           "JUPYTERLAB_SETTINGS_DIR": str(tmp_path / "settings")}
    port = _free_port()
    log = (tmp_path / "lab.log").open("w")
    server = subprocess.Popen(
        [sys.executable, "-m", "jupyterlab", "--no-browser", f"--port={port}",
         "--IdentityProvider.token=t", "--ServerApp.allow_root=True",
         "--ServerApp.port_retries=0",  # this port or none: not a neighbour nobody polls
         f"--ServerApp.root_dir={folder}", "--LabApp.expose_app_in_browser=True",
         "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate"],
        env=env, stdout=log, stderr=subprocess.STDOUT)
    base = f"http://127.0.0.1:{port}"
    try:
        end = time.time() + 60
        while True:
            assert server.poll() is None, (tmp_path / "lab.log").read_text()[-2000:]
            try:
                urllib.request.urlopen(f"{base}/api/status?token=t", timeout=1)
                break
            except OSError:
                assert time.time() < end, "JupyterLab did not start in 60 s"
                time.sleep(0.2)
        yield base, folder, tmp_path / "runtime"
    finally:
        server.terminate()
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait(timeout=20)
        log.close()


def _kernel_client(connection_file: Path):
    import jupyter_client

    client = jupyter_client.BlockingKernelClient(connection_file=str(connection_file))
    client.load_connection_file()
    client.start_channels()
    return client


def _ask(client, code: str) -> str:
    """Run ``code`` in the notebook's kernel (a second client on it); its printed text."""
    printed: list[str] = []

    def hook(msg):
        if msg["msg_type"] == "stream":
            printed.append(msg["content"]["text"])
        elif msg["msg_type"] == "error":
            printed.append("\n".join(msg["content"]["traceback"]))

    reply = client.execute_interactive(code, output_hook=hook, timeout=60)
    assert reply["content"]["status"] == "ok", "".join(printed)
    return "".join(printed)


def _pixels(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def test_the_widget_orbits_in_jupyterlab(needs_gl, lab, tmp_path):
    from playwright.sync_api import sync_playwright

    base, folder, runtime = lab
    start = time.time()
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=shutil.which("chromium"),
                                    args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": 1100, "height": 1300})
            page.set_default_timeout(TIMEOUT_MS)
            page.goto(f"{base}/lab/tree/tour.ipynb?token=t")
            page.wait_for_function(f"window.jupyterapp && {KERNEL}?.status === 'idle'")
            page.evaluate("jupyterapp.commands.execute('notebook:run-all-cells')")
            image = page.locator("img.renderview-view").first
            image.wait_for()
            page.wait_for_function(  # every cell ran: the last one's line is printed
                "document.body.innerText.includes('the saved scene renders to the view')")
            kernel_id = page.evaluate(f"{KERNEL}.id")
            client = _kernel_client(runtime / f"kernel-{kernel_id}.json")
            try:
                # The page wrote nothing back: the tour's tuned shininess is not snapped to
                # the log slider's steps (10^1.8 = 63.1 shows for 64).
                tuned = _ask(client, "m = view.scene.material\nprint(m.shininess, m.diffuse)")
                assert tuned.strip() == "64.0 (0.8, 0.3, 0.2)"
                before_camera = json.loads(_ask(client, "import json, dataclasses\nprint(json."
                                                "dumps(dataclasses.asdict(view.scene.camera)))"))
                time.sleep(0.5)  # the last frame sent has been shown
                before = _pixels(image.screenshot())
                box = image.bounding_box()
                x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
                page.mouse.move(x, y)
                page.mouse.down()
                for k in range(1, 11):
                    page.mouse.move(x + 8 * k, y + 2 * k)
                page.mouse.up()
                # The page's events and this client's requests reach the kernel by different
                # routes: wait until the drag has arrived and ended there.
                end = time.time() + 30
                while True:
                    after_camera = json.loads(_ask(
                        client, "print(json.dumps({**dataclasses.asdict(view.scene.camera), "
                                "'dragging': view._drag is not None}))"))
                    if (after_camera["position"] != before_camera["position"]
                            and not after_camera["dragging"]) or time.time() > end:
                        break
                    time.sleep(0.2)
                _ask(client, "import numpy as np\nview.save('dragged.toml')\n"
                             "np.save('shown.npy', view.snapshot())")
            finally:
                client.stop_channels()
            end = time.time() + 30  # the full-quality frame after the release reaches the page
            while True:
                after = _pixels(image.screenshot())
                if np.abs(after - before).max() > 40 or time.time() > end:
                    break
                time.sleep(0.2)
            widget = page.locator(".jp-OutputArea-output", has=image).first
            shot = widget.screenshot()
            (tmp_path / "widget.png").write_bytes(shot)
            if os.environ.get("PHONGVIEW_WIDGET_SCREENSHOT"):
                Path(os.environ["PHONGVIEW_WIDGET_SCREENSHOT"]).write_bytes(shot)
        finally:
            browser.close()
    print(f"the browser session took {time.time() - start:.1f} s")
    assert (np.abs(after - before) > 40).mean() > 0.02, "the dragged image did not change"
    moved = np.subtract(after_camera["position"], before_camera["position"])
    assert np.linalg.norm(moved) > 0.1, "the drag did not move the kernel's camera"
    radius = [np.linalg.norm(np.subtract(c["position"], c["target"]))
              for c in (before_camera, after_camera)]
    assert after_camera["target"] == before_camera["target"]  # an orbit: about the target
    assert radius[1] == pytest.approx(radius[0], rel=1e-9)
    cli = tmp_path / "cli.png"
    subprocess.run([sys.executable, "-m", "phongview", "render", "--scene",
                    str(folder / "dragged.toml"), "-o", str(cli), "-q"], check=True, timeout=120)
    assert np.array_equal(np.asarray(Image.open(cli).convert("RGBA")),
                          np.load(folder / "shown.npy"))
