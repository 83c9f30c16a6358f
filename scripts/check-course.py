#!/usr/bin/env python3
"""Browser check of a published course (`gearscope publish`), run by
scripts/check-course.sh:

1. every link and every recording of the landing page and of each lesson
   page answers 200 from the server (no broken link);
2. a lesson's numbers equal `gearscope run --summary` of the same case;
3. headless Chromium, driven over the DevTools protocol, opens the landing
   page and one lesson's "open in the viewer" link, and the viewer shows the
   recording's views (the picture differs from the loading screen: more than
   a fifth of its pixels off the background, several distinct colours),
   not the loading screen or an error.

usage: check-course.py --site URL --dir DIR --gearscope BIN --out OUT_DIR [--lesson N] [--wait S]
"""

import argparse
import base64
import html.parser
import io
import json
import subprocess
import sys
import time
import urllib.parse
import urllib.request

import websocket  # websocket-client
from PIL import Image


class Links(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.links = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for k in ("href", "src", "data-rrd"):
            if k in a and a[k]:
                self.links.append(a[k])


def fetch(url):
    with urllib.request.urlopen(url, timeout=30) as r:
        return r.status, r.read()


def check_links(site):
    status, body = fetch(site + "index.html")
    assert status == 200, f"landing page: {status}"
    pages = ["index.html"]
    p = Links()
    p.feed(body.decode())
    pages += [l for l in p.links if l.endswith(".html") and "://" not in l]
    seen, broken = set(), []
    for page in dict.fromkeys(pages):
        _, body = fetch(site + page)
        p = Links()
        p.feed(body.decode())
        for l in p.links:
            if "://" in l or l.startswith("#"):
                continue
            target = urllib.parse.urljoin(site + page, l).split("?")[0]
            if target in seen:
                continue
            seen.add(target)
            try:
                s, _ = fetch(target)
                if s != 200:
                    broken.append((page, l, s))
            except Exception as e:  # noqa: BLE001 - any failure is a broken link
                broken.append((page, l, str(e)))
    assert not broken, f"broken links: {broken}"
    print(f"links: {len(seen)} targets of {len(set(pages))} pages answer 200")


def check_numbers(site, gs, out):
    course = json.loads(fetch(site + "course.json")[1])
    # The lessons of the seed case against `gearscope run` of the seed preset.
    subprocess.run([gs, "run", "--preset", "seed", "--no-recording", "--quiet",
                    "--summary", f"{out}/seed-summary.json"], check=True, stdout=subprocess.DEVNULL)
    s = json.load(open(f"{out}/seed-summary.json"))
    faulty = next(c for c in s["conditions"] if c["label"] == "faulty")
    healthy = next(c for c in s["conditions"] if c["label"] == "healthy")
    expect = {
        "mesh_frequency": s["mesh_frequency_hz"],
        "rotation_frequency": s["rotation_frequency_hz"],
        "max_dte_faulty": faulty["peaks"]["max_dte_m"] * 1e6,
        "max_dte_healthy": healthy["peaks"]["max_dte_m"] * 1e6,
        "kurtosis_faulty": faulty["indicators"]["kurtosis"],
        "kurtosis_healthy": healthy["indicators"]["kurtosis"],
    }
    checked = 0
    for lesson in course["lessons"]:
        figs = lesson["figures"].get("seed")
        if not figs:
            continue
        for k, v in expect.items():
            got = figs[k]["value"]
            assert abs(got - v) <= 1e-9 * max(1.0, abs(v)), f"{lesson['title']}: {k} = {got}, run gives {v}"
            checked += 1
    assert checked >= 6, "no lesson of the seed case"
    # And the page shows them: lesson 4 prints the mesh frequency in four digits.
    page = fetch(site + "lesson-4.html")[1].decode()
    fm = f"{s['mesh_frequency_hz']:.0f} Hz"
    assert fm in page, f"lesson-4.html does not show {fm}"
    print(f"numbers: {checked} figures of the seed lessons equal `gearscope run --summary` (f_m {fm} on the page)")


class Browser:
    def __init__(self, port):
        self.port = port
        for _ in range(100):
            try:
                tabs = json.loads(fetch(f"http://127.0.0.1:{port}/json")[1])
                page = next(t for t in tabs if t["type"] == "page")
                break
            except Exception:  # noqa: BLE001 - still starting
                time.sleep(0.3)
        else:
            raise SystemExit("chromium's DevTools endpoint did not come up")
        self.ws = websocket.create_connection(page["webSocketDebuggerUrl"], timeout=120)
        self.n = 0

    def call(self, method, **params):
        self.n += 1
        self.ws.send(json.dumps({"id": self.n, "method": method, "params": params}))
        while True:
            m = json.loads(self.ws.recv())
            if m.get("id") == self.n:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m.get("result", {})

    def shot(self, path):
        data = base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])
        open(path, "wb").write(data)
        return Image.open(io.BytesIO(data)).convert("RGB")


def off_background(img):
    small = img.resize((320, 200))
    px = [small.getpixel((x, y)) for y in range(small.height) for x in range(small.width)]
    bg = max(set(px), key=px.count)
    off = sum(1 for p in px if sum(abs(a - b) for a, b in zip(p, bg)) > 40) / len(px)
    colours = len({(p[0] // 32, p[1] // 32, p[2] // 32) for p in px})
    return off, colours


def check_browser(site, out, port, lesson, wait):
    b = Browser(port)
    b.call("Page.enable")
    b.call("Runtime.enable")
    b.call("Emulation.setDeviceMetricsOverride", width=1280, height=800, deviceScaleFactor=1, mobile=False)
    # The viewer follows the system's colour scheme; the course is read in its dark theme.
    b.call("Emulation.setEmulatedMedia", features=[{"name": "prefers-color-scheme", "value": "dark"}])
    b.call("Page.navigate", url=site + "index.html")
    time.sleep(3)
    b.shot(f"{out}/course-landing.png")
    b.call("Page.navigate", url=site + f"lesson-{lesson}.html")
    time.sleep(3)
    b.shot(f"{out}/course-lesson.png")
    href = b.call("Runtime.evaluate", expression="document.querySelector('a.open').href")["result"]["value"]
    assert "viewer/index.html?url=" in href and "renderer=webgl" in href, href
    rec = urllib.parse.unquote(href.split("url=")[1].split("&")[0])
    assert rec.startswith("http://") and rec.endswith(".rrd"), rec
    t0 = time.time()
    b.call("Page.navigate", url=href)
    # Until the picture shows the views and has stopped changing (the data
    # streams in after the layout: two shots 10 s apart within 1 %).
    off, colours, last = 0.0, 0, -1.0
    while time.time() - t0 < wait:
        time.sleep(10)
        img = b.shot(f"{out}/course-viewer.png")
        off, colours = off_background(img)
        if off > 0.2 and colours > 20 and abs(off - last) < 0.01 and time.time() - t0 > 60:
            break
        last = off
    took = time.time() - t0
    print(f"viewer: lesson {lesson}'s recording shown after {took:.0f} s: {off:.0%} of pixels off the background, {colours} colour cells ({out}/course-viewer.png)")
    assert off > 0.2 and colours > 20, "the viewer shows no recording (loading screen or error)"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--site", required=True)
    ap.add_argument("--gearscope", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--devtools-port", type=int, default=9223)
    ap.add_argument("--lesson", type=int, default=4)
    ap.add_argument("--wait", type=float, default=180)
    a = ap.parse_args()
    site = a.site.rstrip("/") + "/"
    check_links(site)
    check_numbers(site, a.gearscope, a.out)
    check_browser(site, a.out, a.devtools_port, a.lesson, a.wait)


if __name__ == "__main__":
    sys.exit(main())
