"""The HTML replay's triangle budget, measured in headless Chromium on SwiftShader (the CPU WebGL
that CI and a machine without a GPU have): one sphere mesh of about 2M triangles (a binary STL on
one link) replayed at several ``max_triangles``; prints the triangles embedded, the file size, the
time to the first picture and the milliseconds per frame (20 frames, each a new sample drawn with
the shadow pass and waited for by a 1-pixel readPixels).

    .venv/bin/python benches/replay_budget.py [max_triangles ...]

Not part of make test (speed is never tested there)."""

from __future__ import annotations

import os
import struct
import sys
import tempfile
import time

import numpy as np

import treedyn as td
from treedyn.replay import write_html

FLAGS = ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=800,600",
         "--force-device-scale-factor=1", "--use-angle=swiftshader", "--enable-unsafe-swiftshader")


def sphere(n_lat: int, n_lon: int) -> np.ndarray:
    """(m, 3, 3) triangles of a UV sphere of radius 1."""
    th = np.linspace(-np.pi / 2, np.pi / 2, n_lat + 1)
    ph = np.linspace(0, 2 * np.pi, n_lon + 1)
    p = np.stack([np.cos(th)[:, None] * np.cos(ph), np.cos(th)[:, None] * np.sin(ph),
                  np.sin(th)[:, None] * np.ones_like(ph)], axis=-1)
    a, b, c, d = p[:-1, :-1], p[:-1, 1:], p[1:, 1:], p[1:, :-1]
    return np.concatenate([np.stack([a, b, c], axis=2).reshape(-1, 3, 3), np.stack([a, c, d], axis=2).reshape(-1, 3, 3)])


def main(budgets: list[int]) -> None:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    work = tempfile.mkdtemp(prefix="treedyn-budget-")
    tri = sphere(700, 1400).astype("<f4")
    rec = np.zeros(len(tri), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["v"] = tri
    with open(os.path.join(work, "s.stl"), "wb") as fh:
        fh.write(b"\0" * 80 + struct.pack("<I", len(tri)) + rec.tobytes())
    urdf = f"""<robot name="sphere"><link name="base"/><joint name="j" type="revolute"><parent link="base"/>
      <child link="ball"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <link name="ball"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
      <visual><geometry><mesh filename="{work}/s.stl" scale="0.3 0.3 0.3"/></geometry></visual></link></robot>"""
    model = td.Model.from_urdf(urdf)

    class Traj:
        t = np.linspace(0.0, 1.0, 51)
        q = np.sin(2 * np.pi * t)[:, None]

    opts = webdriver.ChromeOptions()
    opts.binary_location = "/usr/bin/chromium"
    for a in FLAGS:
        opts.add_argument(a)
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    driver.set_page_load_timeout(600)
    driver.set_script_timeout(600)
    page = os.path.join(work, "b.html")
    try:
        for budget in budgets:
            write_html(model, Traj, page, max_triangles=budget)
            t0 = time.time()
            driver.get("file://" + page)
            while not driver.execute_script("return !!window.treedynViewer && treedynViewer.state.frames > 0"):
                time.sleep(0.05)
            load = time.time() - t0
            ms = driver.execute_script("""treedynViewer.pause();
              var gl = treedynViewer.renderer.getContext(), px = new Uint8Array(4), t = performance.now();
              for (var i = 0; i < 20; i++) { treedynViewer.setTime(i * 0.05); gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px); }
              return (performance.now() - t) / 20;""")
            drawn = driver.execute_script("return treedynViewer.state.drawn")
            print(f"max_triangles={budget}: {drawn} triangles drawn (with the shadow pass), "
                  f"file {os.path.getsize(page) / 1e6:.1f} MB, first picture {load:.1f} s, {ms:.0f} ms/frame", flush=True)
    finally:
        driver.quit()


if __name__ == "__main__":
    main([int(x) for x in sys.argv[1:]] or [2_000_000, 1_000_000, 500_000, 250_000, 100_000])
