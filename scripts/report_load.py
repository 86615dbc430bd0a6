"""Time a report.html's load in headless Chromium with the tests' flags: wall time until
window.mcplan.ready, and the page's first 3-D frame and first paint (ms after navigation).
Optional (pip install websocket-client); the tests measure the same in Rust.

    python3 scripts/report_load.py plan/report.html
"""
import json, subprocess, sys, tempfile, time, urllib.request, websocket, os
page = os.path.abspath(sys.argv[1]); port = 9333
prof = tempfile.mkdtemp()
p = subprocess.Popen(["chromium", "--headless", "--no-sandbox", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run", "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader", "--hide-scrollbars", "--window-size=1400,1000",
    f"--remote-debugging-port={port}", f"--user-data-dir={prof}", "about:blank"],
    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
for _ in range(100):
    try:
        tabs = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json")); break
    except Exception: time.sleep(0.1)
ws = websocket.create_connection([t for t in tabs if t["type"] == "page"][0]["webSocketDebuggerUrl"], timeout=300)
n = [0]
def call(method, **params):
    n[0] += 1; ws.send(json.dumps({"id": n[0], "method": method, "params": params}))
    while True:
        m = json.loads(ws.recv())
        if m.get("id") == n[0]: return m.get("result")
t0 = time.time(); call("Page.navigate", url="file://" + page)
while True:
    r = call("Runtime.evaluate", expression="String(!!(window.mcplan && window.mcplan.ready))", returnByValue=True)
    if r and r["result"].get("value") == "true": break
    if time.time() - t0 > 300: print("not ready in 300 s"); break
    time.sleep(0.05)
r = call("Runtime.evaluate", expression="JSON.stringify([performance.getEntriesByName('mcplan-first-frame')[0]?.startTime ?? -1, performance.getEntriesByName('first-contentful-paint')[0]?.startTime ?? -1])", returnByValue=True)
print(f"ready after {time.time()-t0:.2f} s wall; [first frame, first paint] ms: {r['result']['value']}")
p.kill()
