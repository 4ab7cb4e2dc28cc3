#!/usr/bin/python3
"""report.html renders in headless Chromium: a real (small) campaign input, the report, a
screenshot that is not blank, and every <img> loaded.

    test_report_chromium.py --sim BFTSMPC_SIM --work DIR

The campaign input: the fixture campaign.json (tests/plots/fixtures/campaign, hand-made, issue 12's
schema) and a runs.jsonl made here from real bftsmpc-sim runs of the fixture's (scenario, method,
seed) combinations; the report re-runs the worst run per method into DIR/campaign/worst/ and must
find the same J_sim. Chromium (Debian's `chromium`) is started by this test, once per page, with
its own profile directory, and stopped (its process group killed) if it has not finished within
CHROMIUM_TIMEOUT_S; a Chromium that is missing or cannot start fails the test with the reason.
A control page with one corrupted image must be reported as not fully loaded: the probe can fail.
"""
import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
import plot_checks  # noqa: E402

FIXTURE = os.path.join(HERE, "fixtures", "campaign", "campaign.json")
CHROMIUM_TIMEOUT_S = 120
# Appended to a copy of the page (never to the report): after the load event it records on <body>
# how many images decoded with a non-zero natural width.
PROBE = ("<script>window.addEventListener('load',function(){var im=document.images,ok=0;"
         "for(var i=0;i<im.length;i++){if(im[i].complete&&im[i].naturalWidth>0)ok++;}"
         "document.body.setAttribute('data-probe','images '+ok+'/'+im.length);});</script>")


class Failure(Exception):
    pass


def chromium_binary():
    for name in ("chromium", "chromium-browser"):
        p = shutil.which(name)
        if p:
            return p
    raise Failure("chromium not found on PATH: install Debian's package 'chromium' (scripts/install_deps.sh)")


def chromium(binary, work, url, *action):
    """Runs headless Chromium on url with the given action flag(s); returns its stdout."""
    profile = plot_checks.fresh_dir(os.path.join(work, "chromium-profile"))
    cmd = [binary, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-extensions",
           "--hide-scrollbars", f"--user-data-dir={profile}", "--virtual-time-budget=20000", *action, url]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        out, err = p.communicate(timeout=CHROMIUM_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
        raise Failure(f"chromium did not finish within {CHROMIUM_TIMEOUT_S} s: {' '.join(cmd)}")
    if p.returncode != 0:
        raise Failure(f"chromium could not run (exit {p.returncode}): {' '.join(cmd)}\n{err[-2000:]}")
    return out


def make_campaign(sim, work):
    cdir = plot_checks.fresh_dir(os.path.join(work, "campaign"))
    shutil.copy(FIXTURE, cdir)
    with open(FIXTURE) as f:
        campaign = json.load(f)
    with open(os.path.join(cdir, "runs.jsonl"), "w") as out:
        for s in campaign["scenarios"]:
            scen = os.path.join(REPO, "scenarios", s["scenario"] + ".yaml")
            for m in s["methods"]:
                for seed in range(1, s["seeds"] + 1):
                    d = plot_checks.run_sim(sim, scen, m["method"], seed,
                                            os.path.join(work, "runs", f"{s['scenario']}-{m['method']}-{seed}"))
                    with open(os.path.join(d, "summary.json")) as f:
                        out.write(json.dumps(json.load(f)) + "\n")
    return cdir, sum(len(s["methods"]) for s in campaign["scenarios"])


def probe(binary, work, page_path, name):
    with open(page_path) as f:
        page = f.read()
    probe_path = os.path.join(work, name)
    with open(probe_path, "w") as f:
        f.write(page.replace("</body>", PROBE + "</body>"))
    dom = chromium(binary, work, "file://" + probe_path, "--dump-dom")
    m = re.search(r'data-probe="images (\d+)/(\d+)"', dom)
    if not m:
        raise Failure(f"{name}: the load probe did not run (no data-probe in the DOM Chromium dumped)")
    return int(m.group(1)), int(m.group(2)), page.count("<img ")


def screenshot_checks(binary, work, url):
    shot = os.path.join(work, "report.png")
    chromium(binary, work, url, "--window-size=1200,3000", f"--screenshot={shot}")
    if not os.path.exists(shot):
        raise Failure("chromium wrote no screenshot")
    import matplotlib.image as mimage
    a = mimage.imread(shot)[..., :3]
    ink = (a < plot_checks.BACKGROUND).any(axis=2)
    colours = len({tuple(p) for p in (a[::7, ::7].reshape(-1, 3) * 255).astype(int).tolist()})
    rows, cols, frac = float(ink.any(axis=1).mean()), float(ink.any(axis=0).mean()), float(ink.mean())
    print(f"screenshot {a.shape[1]}x{a.shape[0]}: non-background {frac:.1%} of pixels, in {rows:.0%} of rows, "
          f"{cols:.0%} of columns, {colours} colours (sampled)")
    if frac < 0.02 or rows < 0.5 or cols < 0.5 or colours < 16:
        raise Failure("the screenshot is blank or nearly so")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sim", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    work = plot_checks.fresh_dir(os.path.abspath(a.work))
    try:
        binary = chromium_binary()
        cdir, n_methods = make_campaign(a.sim, work)
        p = subprocess.run(["/usr/bin/python3", os.path.join(REPO, "plots", "report.py"), cdir, "--sim", a.sim],
                           capture_output=True, text=True)
        if p.returncode != 0:
            raise Failure(f"report.py exited {p.returncode}: {p.stderr[-2000:]}")
        page_path = os.path.join(cdir, "report.html")
        with open(page_path) as f:
            page = f.read()
        reproduced = page.count("reproduces the campaign's J_sim")
        if reproduced != n_methods or "class='err'" in page:
            raise Failure(f"{reproduced} of {n_methods} worst-run re-runs reproduce their J_sim, or the report shows an error")
        print(f"report.html: {len(page) // 1024} KiB, {page.count('<img ')} images, {reproduced} worst runs re-run")
        screenshot_checks(binary, work, "file://" + page_path)
        ok, total, imgs = probe(binary, work, page_path, "probe.html")
        print(f"images loaded: {ok}/{total} (the page has {imgs} <img>)")
        if total != imgs or ok != total or total < 10:
            raise Failure(f"not every image loaded: {ok} of {total} ({imgs} <img> in the page)")
        # Control: a page with one good and one corrupted image must come out as 1/2.
        good = re.search(r"<img src='data:image/png;base64,[^']*' alt='[^']*'>", page).group(0)
        broken = good.replace("base64,iVBOR", "base64,AAAAA")
        control = os.path.join(work, "control.html")
        with open(control, "w") as f:
            f.write(f"<!DOCTYPE html><html><body>{good}{broken}</body></html>")
        ok_c, total_c, _ = probe(binary, work, control, "control-probe.html")
        print(f"control page (one corrupted image): images loaded {ok_c}/{total_c}")
        if (ok_c, total_c) != (1, 2):
            raise Failure(f"the probe did not catch the corrupted image ({ok_c}/{total_c}, expected 1/2)")
    except Failure as e:
        print(f"FAIL: {e}")
        return 1
    print("ok: report.html renders, is not blank, every image loaded")
    return 0


if __name__ == "__main__":
    sys.exit(main())
