#!/usr/bin/env python3
"""Browser check of a published course (`gearscope publish`), run by
scripts/check-course.sh:

1. every link and every recording of the landing page and of each lesson
   page answers 200 from the server (no broken link);
2. a lesson's numbers equal `gearscope run --summary` of the same case; the
   growing crack's equal `gearscope sweep` of the sweep file the page offers;
   the measured lesson's equal `gearscope analyze` of the records the page
   offers, and those records equal what scripts/synthetic-measurement.py
   writes;
3. headless Chromium, driven over the DevTools protocol with the system's
   colour scheme set to light, opens the landing page and one lesson's "open
   in the viewer" link, and the viewer shows the recording's views (the
   picture differs from the loading screen: more than a fifth of its pixels
   off the background, several distinct colours), not the loading screen or
   an error, in the dark theme its white labels are drawn for (a dark
   background).

usage: check-course.py --site URL --gearscope BIN --out OUT_DIR [--lesson N] [--wait S]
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
    check_grow(site, gs, out, course)
    check_measured(site, gs, out, course)


def close(got, want, what, rel=1e-9):
    assert abs(got - want) <= rel * max(1.0, abs(want)), f"{what}: the page has {got}, the command gives {want}"


def check_grow(site, gs, out, course):
    """The growing crack's figures against `gearscope sweep` of the page's sweep file."""
    i, lesson = next((i, l) for i, l in enumerate(course["lessons"]) if "grow" in l["figures"])
    n = i + 1
    sweep = f"{out}/lesson-{n}-sweep.toml"
    open(sweep, "wb").write(fetch(site + f"recordings/lesson-{n}-sweep.toml")[1])
    subprocess.run([gs, "sweep", sweep, "--out-dir", f"{out}/grow", "--quiet"], check=True, stdout=subprocess.DEVNULL)
    rows = [json.loads(l) for l in open(f"{out}/grow/sweep.jsonl") if l.strip()]
    rows = [r for r in rows if "values" in r]
    last = max(rows, key=lambda r: r["values"][0])
    g = lesson["figures"]["grow"]
    checked = 0
    for k, v in g.items():
        if k.startswith("faulty_"):
            close(v["value"], last[k[len("faulty_"):]], f"lesson {n}: {k}")
            checked += 1
    assert checked >= 6, f"lesson {n}: {checked} indicators"
    assert g["largest_size"]["value"] == last["values"][0]
    print(f"numbers: lesson {n}'s {checked} indicators at the deepest crack equal `gearscope sweep` of its sweep file ({g['verdict']['text']})")


def check_measured(site, gs, out, course):
    """The measured lesson against `gearscope analyze` of the page's records, and the records against the script."""
    i, lesson = next((i, l) for i, l in enumerate(course["lessons"]) if "measured" in l["figures"])
    n = i + 1
    paths = {}
    for what in ("measured", "baseline"):
        paths[what] = f"{out}/lesson-{n}-{what}.csv"
        open(paths[what], "wb").write(fetch(site + f"recordings/lesson-{n}-{what}.csv")[1])
        script = f"{out}/script-{what}.csv"
        here = __file__.rsplit("/", 1)[0]
        subprocess.run([sys.executable, f"{here}/synthetic-measurement.py", script]
                       + (["--healthy"] if what == "baseline" else []), check=True)
        a, b = open(paths[what]).read().splitlines(), open(script).read().splitlines()
        assert len(a) == len(b) and a[0] == b[0], f"{what}: {len(a)} lines against the script's {len(b)}"
        worst = max(abs(float(x) - float(y)) for la, lb in zip(a[1:], b[1:]) for x, y in zip(la.split(","), lb.split(",")))
        assert worst <= 1.01e-5, f"{what}: differs from scripts/synthetic-measurement.py by {worst}"
        same = sum(la == lb for la, lb in zip(a, b))
        print(f"records: lesson {n}'s {what} record equals scripts/synthetic-measurement.py ({same} of {len(a)} lines byte for byte, largest difference {worst:g})")
    r = subprocess.run([gs, "analyze", paths["measured"], "--rpm", "3785", "--teeth", "19", "--column", "accel",
                        "--baseline", paths["baseline"], "--json"], check=True, capture_output=True, text=True)
    j = json.loads(r.stdout)
    m = lesson["figures"]["measured"]
    d = j["diagnosis"]
    close(m["speed_rpm"]["value"], j["speed"]["rpm"], "speed_rpm")
    close(m["mesh_frequency"]["value"], d["mesh_frequency_hz"], "mesh_frequency")
    close(m["rotation_frequency"]["value"], d["rotation_frequency_hz"], "rotation_frequency")
    close(m["na4_star"]["value"], j["na4_star"], "na4_star")
    for k in ("kurtosis", "fm4", "na4", "crest_factor"):
        close(m[k]["value"], d["indicators"][k], k)
    page = fetch(site + f"lesson-{n}.html")[1].decode()
    rpm = f"{j['speed']['rpm']:.4g} rpm"
    assert rpm in page, f"lesson-{n}.html does not show {rpm}"
    print(f"numbers: lesson {n}'s figures equal `gearscope analyze --json` of its records (speed {rpm} on the page)")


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
    # A student whose system is light: the site's viewer still opens dark.
    b.call("Emulation.setEmulatedMedia", features=[{"name": "prefers-color-scheme", "value": "light"}])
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
    small = img.resize((320, 200))
    px = [small.getpixel((x, y)) for y in range(small.height) for x in range(small.width)]
    bg = max(set(px), key=px.count)
    lum = 0.2126 * bg[0] + 0.7152 * bg[1] + 0.0722 * bg[2]
    print(f"viewer: background {bg} (luminance {lum:.0f} of 255) with the system set to light")
    assert lum < 80, f"the viewer opened light (background {bg}): the white labels do not read"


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
