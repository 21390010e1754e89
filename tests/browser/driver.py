"""Browser test of `buyofu serve`: starts the server (--json, port 0) and headless
Chromium, drives the page like a person (types a query, hovers, clicks, drags,
downloads), asserts what it shows, and saves screenshots. Python stdlib only.

Usage: driver.py --bin target/release/buyofu --db DEMO.db --out DIR
Prints one line per check and `browser: N passed, M failed`; exit 1 on a failure."""

import argparse
import base64
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cdp import Page, CDPError  # noqa: E402

CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--disable-dev-shm-usage", "--hide-scrollbars", "--mute-audio",
]


class Checks:
    def __init__(self):
        self.passed = 0
        self.failed = 0

    def check(self, name, ok, detail=""):
        if ok:
            self.passed += 1
            print(f"ok   {name} {detail}".rstrip(), flush=True)
        else:
            self.failed += 1
            print(f"FAIL {name} {detail}".rstrip(), flush=True)
        return ok


def start_server(bin_path, db):
    p = subprocess.Popen([bin_path, "--db", db, "serve", "--addr", "127.0.0.1:0", "--json"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = p.stdout.readline()
    if not line:
        p.kill()
        raise SystemExit(f"buyofu serve printed nothing: {p.stderr.read()}")
    return p, json.loads(line)["url"]


def start_chromium(profile):
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if not exe:
        raise SystemExit("chromium is not installed (apt-get install -y chromium)")
    p = subprocess.Popen([exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--remote-debugging-port=0",
                          "--window-size=1280,900", "about:blank"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    port_file = os.path.join(profile, "DevToolsActivePort")
    t0 = time.time()
    while not os.path.exists(port_file) or not open(port_file).read().strip():
        if time.time() - t0 > 30 or p.poll() is not None:
            p.kill()
            raise SystemExit("chromium did not open its DevTools port within 30 s")
        time.sleep(0.1)
    port = open(port_file).read().split()[0]
    for _ in range(100):
        try:
            targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=5))
            pages = [t for t in targets if t.get("type") == "page"]
            if pages:
                return p, pages[0]["webSocketDebuggerUrl"]
        except OSError:
            pass
        time.sleep(0.1)
    p.kill()
    raise SystemExit("chromium has no page target")


def centre(page, selector):
    r = page.eval(f"(() => {{ const e = document.querySelector({json.dumps(selector)}); if (!e) return null;"
                  f" e.scrollIntoView({{block: 'center'}}); const b = e.getBoundingClientRect();"
                  f" return [b.x + b.width / 2, b.y + b.height / 2]; }})()")
    if not r:
        raise CDPError(f"no element {selector}")
    return r


def mouse(page, kind, x, y, button="none", clicks=0):
    page.call("Input.dispatchMouseEvent", type=kind, x=x, y=y, button=button, clickCount=clicks,
              buttons=1 if button == "left" and kind != "mouseReleased" else 0)


def screenshot(page, path, width, height, mobile=False):
    page.call("Emulation.setDeviceMetricsOverride", width=width, height=height, deviceScaleFactor=1, mobile=mobile)
    time.sleep(0.4)
    shot = page.call("Page.captureScreenshot", format="png")
    with open(path, "wb") as f:
        f.write(base64.b64decode(shot["data"]))


def run(args, c):
    server, url = start_server(args.bin, args.db)
    profile = tempfile.mkdtemp(prefix="buyofu-chromium-")
    chromium = None
    try:
        chromium, ws = start_chromium(profile)
        page = Page(ws)
        page.call("Page.enable")
        page.call("Runtime.enable")
        page.call("Emulation.setDeviceMetricsOverride", width=1280, height=900, deviceScaleFactor=1, mobile=False)
        page.call("Page.navigate", url=url + "/")
        page.wait_for("document.body && document.body.dataset.ready === '1'", what="the page to start")
        c.check("page starts with the database ready", page.eval("document.getElementById('notice').hidden"),
                page.eval("document.getElementById('notice').textContent"))

        # Type the query a key at a time, as a person would.
        page.eval("document.getElementById('q').focus()")
        for ch in args.query[:2]:
            page.call("Input.insertText", text=ch)
        n_suggest = page.wait_for("document.querySelectorAll('#suggest li').length", timeout=5, what="suggestions")
        c.check("suggestions from the vocabulary while typing", n_suggest > 0, f"({n_suggest} for '{args.query[:2]}')")
        for ch in args.query[2:]:
            page.call("Input.insertText", text=ch)
        page.call("Input.dispatchKeyEvent", type="keyDown", key="Enter", code="Enter", windowsVirtualKeyCode=13)
        page.call("Input.dispatchKeyEvent", type="keyUp", key="Enter", code="Enter", windowsVirtualKeyCode=13)
        n = int(page.wait_for("+(document.body.dataset.results || 0)", what="result cards"))
        c.check("cards appear", n > 0 and page.eval("document.querySelectorAll('.card').length") == n, f"({n} cards)")
        page.wait_for("[...document.querySelectorAll('.card')].every(c => +c.dataset.frames > 0)", what="frames of every card")
        ink = page.eval("buyofuCheck.ink(0)")
        c.check("the first card's canvas shows a figure", ink > 500, f"({ink} non-background pixels)")
        c.check("every card's canvas is drawn", all(page.eval(f"buyofuCheck.ink({i})") > 500 for i in range(n)))

        # Hover plays.
        x, y = centre(page, ".card canvas")
        f0 = page.eval("buyofuCheck.frame(0)")
        mouse(page, "mouseMoved", x, y)
        time.sleep(0.8)
        f1 = page.eval("buyofuCheck.frame(0)")
        c.check("hovering plays: frames advance", f1 != f0, f"(frame {f0} -> {f1})")
        mouse(page, "mouseMoved", 2, 2)
        # The play button plays (and keeps playing without hover).
        page.eval("document.querySelectorAll('.card')[1 % document.querySelectorAll('.card').length].querySelector('.play').click()")
        k = 1 % n
        g0 = page.eval(f"buyofuCheck.frame({k})")
        time.sleep(0.8)
        g1 = page.eval(f"buyofuCheck.frame({k})")
        c.check("the play button plays", g1 != g0, f"(card {k}: frame {g0} -> {g1})")
        # The slider scrubs.
        page.eval("(() => { const s = document.querySelector('.card .scrub'); s.value = String(Math.floor(+s.max / 2));"
                  " s.dispatchEvent(new Event('input')); })()")
        want = page.eval("Math.floor(+document.querySelector('.card .scrub').max / 2)")
        c.check("the slider scrubs", page.eval("buyofuCheck.frame(0)") == want, f"(frame {want})")
        # Dragging orbits the camera: the picture changes, the frame does not.
        before = page.eval("document.querySelector('.card canvas').toDataURL()")
        cam0 = page.eval("buyofuCheck.camera(0)")
        x, y = centre(page, ".card canvas")
        mouse(page, "mousePressed", x, y, "left", 1)
        for dx in range(0, 90, 15):
            mouse(page, "mouseMoved", x + dx, y, "left")
        mouse(page, "mouseReleased", x + 90, y, "left", 1)
        after = page.eval("document.querySelector('.card canvas').toDataURL()")
        cam1 = page.eval("buyofuCheck.camera(0)")
        c.check("dragging orbits the camera", before != after and cam0 != cam1, f"(yaw {cam0[0]:.2f} -> {cam1[0]:.2f})")
        mouse(page, "mouseMoved", 2, 2)

        bars = page.eval("[...document.querySelectorAll('.card:first-child .explain .bar .fill')].map(f => f.getBoundingClientRect().width)")
        c.check("explain bars show", bool(bars) and max(bars) > 0, f"({len(bars or [])} bars)")
        segs = page.eval("document.querySelectorAll('.card:first-child .timeline .seg').length")
        cur = page.eval("document.querySelectorAll('.card:first-child .timeline .seg.current').length")
        c.check("the take's timeline shows, with the hit marked", segs > 0 and cur == 1, f"({segs} motions)")
        other = page.eval("(() => { const s = [...document.querySelectorAll('.card:first-child .timeline .seg:not(.current)')];"
                          " if (!s.length) return null; s[0].click(); return +s[0].dataset.motion; })()")
        if other is not None:
            page.wait_for(f"+document.querySelector('.card:first-child').dataset.motion === {other}", what="the jump")
            page.wait_for("document.querySelector('.card:first-child .timeline .seg.current') !== null")
            c.check("clicking the timeline jumps to that motion", True, f"(motion {other})")
        else:
            c.check("clicking the timeline jumps to that motion", False, "(the take has one motion only)")

        # The download is a BVH that re-imports.
        href = page.eval("document.querySelector('.card a.download').href")
        bvh = page.eval(f"fetch({json.dumps(href)}).then(r => r.ok ? r.text() : 'HTTP ' + r.status)", await_promise=True)
        clip = os.path.join(args.out, "download.bvh")
        with open(clip, "w") as f:
            f.write(bvh)
        reimport_db = os.path.join(profile, "reimport.db")
        r = subprocess.run([args.bin, "--db", reimport_db, "import", "--json", clip], capture_output=True, text=True)
        ok = r.returncode == 0 and bvh.startswith("HIERARCHY")
        imported = json.loads(r.stdout).get("takes_added") if ok else None
        c.check("the download is a BVH that re-imports", ok and imported == 1,
                f"({len(bvh)} bytes; import exit {r.returncode} {r.stderr.strip()[:200]})")

        errors = [e for e in page.events if e.get("method") == "Runtime.exceptionThrown"]
        c.check("no uncaught script errors", not errors, json.dumps(errors)[:300] if errors else "")

        os.makedirs(args.out, exist_ok=True)
        wide = os.path.abspath(os.path.join(args.out, "serve.png"))
        screenshot(page, wide, 1280, 900)
        print(f"screenshot: {wide}", flush=True)
        phone = os.path.abspath(os.path.join(args.out, "serve-phone.png"))
        screenshot(page, phone, 390, 844, mobile=True)
        overflow = page.eval("document.documentElement.scrollWidth - window.innerWidth")
        c.check("fits a phone's width (no sideways scrolling)", overflow <= 1, f"({overflow} px over)")
        print(f"screenshot: {phone}", flush=True)

        # "More like this" on the first card: the motions most alike it, itself left out.
        page.eval("document.body.dataset.results = ''")
        liked = page.eval("(() => { const c = document.querySelector('.card');"
                          " c.querySelector('button.like').click(); return +c.dataset.motion; })()")
        page.wait_for(f"document.body.dataset.like === '{liked}' && +(document.body.dataset.results || 0) > 0",
                      what="the more-like-this cards")
        ids = page.eval("[...document.querySelectorAll('.card')].map(c => +c.dataset.motion)")
        summary = page.eval("document.getElementById('summary').textContent")
        c.check("more like this: cards of other motions", bool(ids) and liked not in ids and "like motion" in summary,
                f"({len(ids)} cards like motion {liked}: {summary[:60]})")
        like_png = os.path.abspath(os.path.join(args.out, "serve-like.png"))
        screenshot(page, like_png, 1280, 900)
        print(f"screenshot: {like_png}", flush=True)
        errors = [e for e in page.events if e.get("method") == "Runtime.exceptionThrown"]
        c.check("no uncaught script errors after more like this", not errors,
                json.dumps(errors)[:300] if errors else "")
    finally:
        if chromium:
            chromium.kill()
            chromium.wait()
        server.kill()
        server.wait()
        shutil.rmtree(profile, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--db", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--query", default="mae geri")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    c = Checks()
    t0 = time.time()
    try:
        run(args, c)
    except (CDPError, OSError) as e:
        c.check("the browser session ran to the end", False, str(e))
    print(f"browser test took {time.time() - t0:.1f} s", flush=True)
    print(f"browser: {c.passed} passed, {c.failed} failed", flush=True)
    sys.exit(1 if c.failed else 0)


if __name__ == "__main__":
    main()
