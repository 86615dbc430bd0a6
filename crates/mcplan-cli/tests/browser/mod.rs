//! Headless Chromium (Debian's `chromium`, which `.ci/run` installs) driven over the DevTools
//! protocol (headless_chrome), and the checks every `report.html` must pass in it.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use headless_chrome::protocol::cdp::Page::CaptureScreenshotFormatOption;
use headless_chrome::protocol::cdp::Runtime::ConsoleAPICalledEventTypeOption;
use headless_chrome::protocol::cdp::types::Event;
use headless_chrome::{Browser, LaunchOptions, Tab};

/// The browser, with a fresh profile that lives as long as it does.
pub struct Chromium {
    pub browser: Browser,
    _profile: tempfile::TempDir,
}

/// Console errors, uncaught exceptions and log-domain errors seen by a tab.
pub type Errors = Arc<Mutex<Vec<String>>>;

impl Chromium {
    /// Starts `/usr/bin/chromium` headless with the background network off and WebGL on
    /// SwiftShader (no GPU here).
    pub fn start() -> Self {
        let profile = tempfile::tempdir().unwrap();
        let path = PathBuf::from("/usr/bin/chromium");
        assert!(
            path.exists(),
            "Debian's chromium is not installed (apt-get install -y chromium chromium-driver; .ci/run does it)"
        );
        let args: Vec<&OsStr> = [
            "--headless",
            "--no-sandbox",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--hide-scrollbars",
        ]
        .iter()
        .map(OsStr::new)
        .collect();
        let options = LaunchOptions::default_builder()
            .path(Some(path))
            .headless(false) // "--headless" is in `args`: the library's flag set is not ours
            .sandbox(true) // "--no-sandbox" is in `args`
            .enable_gpu(true) // no "--disable-gpu": WebGL runs on SwiftShader
            .disable_default_args(true)
            .args(args)
            .window_size(Some((1400, 1000)))
            .user_data_dir(Some(profile.path().to_path_buf()))
            .idle_browser_timeout(Duration::from_secs(120))
            .build()
            .unwrap();
        let browser = Browser::new(options).expect("headless chromium starts");
        Self {
            browser,
            _profile: profile,
        }
    }

    /// Opens `page` in a new tab, collecting errors from before the load on.
    pub fn open(&self, page: &Path) -> (Arc<Tab>, Errors) {
        let tab = self.browser.new_tab().unwrap();
        // Loading is timed by the page's own clock (`wait_ready`); the protocol's waits only
        // need to outlast a busy machine (20 s by default; the simulated report is 13 MB).
        tab.set_default_timeout(Duration::from_secs(120));
        let errors: Errors = Arc::default();
        let sink = errors.clone();
        tab.enable_log().unwrap();
        tab.enable_runtime().unwrap();
        tab.add_event_listener(Arc::new(move |event: &Event| {
            let message = match event {
                Event::RuntimeConsoleAPICalled(e) if e.params.Type == ConsoleAPICalledEventTypeOption::Error => {
                    Some(format!(
                        "console.error: {:?}",
                        e.params.args.iter().map(|a| &a.value).collect::<Vec<_>>()
                    ))
                }
                Event::RuntimeExceptionThrown(e) => Some(format!("exception: {:?}", e.params.exception_details)),
                Event::LogEntryAdded(e) if format!("{:?}", e.params.entry.level).to_lowercase().contains("error") => {
                    Some(format!("log: {}", e.params.entry.text))
                }
                _ => None,
            };
            if let Some(m) = message {
                sink.lock().unwrap().push(m);
            }
        }))
        .unwrap();
        let url = format!("file://{}", page.canonicalize().unwrap().display());
        tab.navigate_to(&url).unwrap();
        tab.wait_until_navigated().unwrap();
        (tab, errors)
    }
}

/// Evaluates `expression` (which must give a string: JSON for anything structured).
pub fn eval(tab: &Tab, expression: &str) -> String {
    let r = tab.evaluate(expression, true).unwrap();
    match r.value {
        Some(serde_json::Value::String(s)) => s,
        other => panic!("{expression}: expected a string, got {other:?} ({:?})", r.description),
    }
}

/// Evaluates `expression` as JSON.
pub fn eval_json(tab: &Tab, expression: &str) -> serde_json::Value {
    serde_json::from_str(&eval(tab, &format!("JSON.stringify({expression})"))).unwrap()
}

/// Waits for the page's first rendered frame (`window.mcplan.ready`) and returns when it came,
/// after navigation started (the page's own clock); fails if that is later than `limit`.
pub fn wait_ready(tab: &Tab, errors: &Errors, limit: Duration) -> Duration {
    let start = Instant::now();
    loop {
        let ready = eval(tab, "String(!!(window.mcplan && window.mcplan.ready))") == "true";
        let seen = errors.lock().unwrap().clone();
        assert!(seen.is_empty(), "errors while loading: {seen:?}");
        if ready {
            let (_, frame) = paint_times(tab);
            let at = Duration::from_secs_f64(frame / 1e3);
            assert!(
                at < limit,
                "the report's first frame came {at:?} after navigation, the limit is {limit:?}"
            );
            return at;
        }
        assert!(
            start.elapsed() < 4 * limit,
            "the report was not ready within {:?}",
            4 * limit
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The page's first contentful paint and first 3-D frame (ms after navigation started).
pub fn paint_times(tab: &Tab) -> (f64, f64) {
    let v = eval_json(
        tab,
        "[performance.getEntriesByName('first-contentful-paint')[0]?.startTime ?? -1,
          performance.getEntriesByName('mcplan-first-frame')[0]?.startTime ?? -1]",
    );
    (v[0].as_f64().unwrap(), v[1].as_f64().unwrap())
}

/// A PNG of the page.
pub fn screenshot(tab: &Tab) -> Vec<u8> {
    tab.capture_screenshot(CaptureScreenshotFormatOption::Png, None, None, true)
        .unwrap()
}

/// The number of pixels of the 3-D view that differ between times `a` and `b` (s), with the
/// robots and overlays shown or, with `robots: false`, everything but the scene hidden.
pub fn changed_pixels(tab: &Tab, a: f64, b: f64, robots: bool) -> u64 {
    let js = format!(
        r#"(() => {{
        const m = window.mcplan, gl = m.renderer.getContext();
        const names = ["planned", "simulated", "support-polygon", "ellipse", "com:planned", "com:simulated"];
        const shown = names.map((n) => m.scene.getObjectByName(n)).filter((o) => o);
        const before = shown.map((o) => o.visible);
        const grab = (t) => {{
          m.setTime(t);
          if (!{robots}) for (const o of shown) o.visible = false;
          m.render();
          const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
          const px = new Uint8Array(4 * w * h);
          gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
          shown.forEach((o, k) => {{ o.visible = before[k]; }});
          return px;
        }};
        const p = grab({a}), q = grab({b});
        let n = 0;
        for (let i = 0; i < p.length; i += 4)
          if (Math.abs(p[i] - q[i]) + Math.abs(p[i + 1] - q[i + 1]) + Math.abs(p[i + 2] - q[i + 2]) > 24) n++;
        return String(n);
      }})()"#
    );
    eval(tab, &js).parse().unwrap()
}

/// The world position (m) of `frame` of the robot named `robot` (`planned`, `simulated`) in
/// the page's scene graph at time `t`.
pub fn world_position(tab: &Tab, robot: &str, frame: &str, t: f64) -> [f64; 3] {
    let v = eval_json(
        tab,
        &format!(
            "(() => {{ const m = window.mcplan; m.setTime({t}); const p = new m.THREE.Vector3();
               m.scene.getObjectByName({robot:?}).getObjectByName({frame:?}).getWorldPosition(p);
               return p.toArray(); }})()"
        ),
    );
    serde_json::from_value(v).unwrap()
}

/// A plot's series as the page holds them: `(name, x, y)`, NaN (no value) as `None`.
pub fn plot_series(tab: &Tab, id: &str) -> Vec<(String, Vec<f64>, Vec<Option<f64>>)> {
    let v = eval_json(tab, &format!("window.mcplan.plot({id:?})"));
    assert!(!v.is_null(), "the report has no plot {id:?}");
    v["series"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let x: Vec<f64> = serde_json::from_value(s["x"].clone()).unwrap();
            let y: Vec<Option<f64>> = serde_json::from_value(s["y"].clone()).unwrap();
            (s["name"].as_str().unwrap().to_string(), x, y)
        })
        .collect()
}

/// The `f32` the page stores of `v` (NaN as `None`).
pub fn as_f32(v: f64) -> Option<f64> {
    (!v.is_nan()).then_some(v as f32 as f64)
}

/// The `f32`s of `values`, as the page stores them.
fn stored(values: &[f64]) -> Vec<Option<f64>> {
    values.iter().map(|&v| as_f32(v)).collect()
}

/// The simulated climb's report: it loads, both robots are drawn, and the simulation's plots
/// hold the numbers of `simulation.json` and `simulation_forces.csv`. With
/// `MCPLAN_SCREENSHOTS=DIR`, writes screenshots at three key-frames there (`docs/` has them).
pub fn check_simulated_report(dir: &Path) {
    let chromium = Chromium::start();
    let (tab, errors) = chromium.open(&dir.join("report.html"));
    let load = wait_ready(&tab, &errors, Duration::from_secs(5));
    let (paint, frame) = paint_times(&tab);
    eprintln!(
        "simulated report ready after {load:?}; first contentful paint {paint:.0} ms, first 3-D frame {frame:.0} ms"
    );
    assert_eq!(eval(&tab, "String(!!window.mcplan.renderer.getContext())"), "true");
    assert_eq!(
        eval(&tab, "String(!!window.mcplan.scene.getObjectByName('simulated'))"),
        "true"
    );
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    let r: mcplan_sim::SimulationReport = serde_json::from_str(&read("simulation.json")).unwrap();
    let margins = plot_series(&tab, "com_margin");
    let none_as_nan = |v: &[Option<f64>]| v.iter().map(|m| m.unwrap_or(f64::NAN)).collect::<Vec<_>>();
    assert_eq!(margins[1].1, r.series.time);
    assert_eq!(margins[1].2, stored(&none_as_nan(&r.series.com_margin)));
    assert_eq!(margins[2].2, stored(&none_as_nan(&r.series.planned_com_margin)));
    // Forces: the CSV's columns.
    let csv = read("simulation_forces.csv");
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let forces = plot_series(&tab, "forces");
    assert_eq!(forces.len(), header.len() - 1);
    for (k, (name, x, y)) in forces.iter().enumerate() {
        assert_eq!(name, header[k + 1]);
        let column: Vec<f64> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(k + 1).unwrap().parse().unwrap())
            .collect();
        assert_eq!(x, &r.series.time);
        assert_eq!(y, &stored(&column), "{name}");
    }
    // The timeline: planned phases and touching intervals of simulation.json.
    let gantt = eval_json(&tab, "window.mcplan.plot('contacts')");
    let rows: Vec<String> = serde_json::from_value(gantt["rows"].clone()).unwrap();
    let bars = |state: &str| -> Vec<(String, f64, f64)> {
        gantt["intervals"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|i| i["state"] == state)
            .map(|i| {
                (
                    rows[i["row"].as_u64().unwrap() as usize].clone(),
                    i["start"].as_f64().unwrap(),
                    i["end"].as_f64().unwrap(),
                )
            })
            .collect()
    };
    let planned: Vec<_> = r
        .planned_phases
        .iter()
        .map(|p| (p.contact.clone(), p.start, p.end))
        .collect();
    let touching: Vec<_> = r
        .contacts
        .iter()
        .flat_map(|c| c.intervals.iter().map(|i| (c.contact.clone(), i[0], i[1])))
        .collect();
    assert_eq!((bars("planned"), bars("touching")), (planned, touching));
    assert_eq!(bars("lost").len(), r.contact_losses.len());
    // Tracking and torques per joint.
    let tracking = eval_json(&tab, "window.mcplan.plot('tracking')");
    let rms: Vec<f64> = serde_json::from_value(tracking["bars"][0]["values"].clone()).unwrap();
    assert_eq!(rms, r.tracking.iter().map(|t| t.rms).collect::<Vec<_>>());
    let torques = eval_json(&tab, "window.mcplan.plot('torques')");
    let peaks: Vec<f64> = serde_json::from_value(torques["bars"][0]["values"].clone()).unwrap();
    assert_eq!(peaks, r.peak_torques.iter().map(|t| t.peak).collect::<Vec<_>>());
    // Both robots move.
    let moved = changed_pixels(&tab, 60.0, 300.0, true);
    assert!(moved > 2000, "{moved} pixels changed");
    if let Some(out) = std::env::var_os("MCPLAN_SCREENSHOTS") {
        let keyframes: Vec<(usize, f64)> =
            serde_json::from_value::<Vec<serde_json::Value>>(eval_json(&tab, "window.mcplan.keyframes"))
                .unwrap()
                .iter()
                .map(|k| (k["state"].as_u64().unwrap() as usize, k["time"].as_f64().unwrap()))
                .collect();
        let n = keyframes.len();
        for &(state, t) in [keyframes[1], keyframes[n / 2], keyframes[n - 1]].iter() {
            eval(
                &tab,
                &format!("(window.mcplan.setTime({t}), window.mcplan.render(), '')"),
            );
            std::thread::sleep(Duration::from_millis(300));
            let path = Path::new(&out).join(format!("report_state{state}.png"));
            std::fs::write(&path, screenshot(&tab)).unwrap();
            eprintln!("wrote {}", path.display());
        }
    }
    let seen = errors.lock().unwrap().clone();
    assert!(seen.is_empty(), "{seen:?}");
}
