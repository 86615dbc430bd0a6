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

/// Waits for the page's first rendered frame (`window.mcplan.ready`) and returns how long the
/// load took; fails after `limit`.
pub fn wait_ready(tab: &Tab, errors: &Errors, limit: Duration) -> Duration {
    let start = Instant::now();
    loop {
        let ready = eval(tab, "String(!!(window.mcplan && window.mcplan.ready))") == "true";
        if ready {
            return start.elapsed();
        }
        let seen = errors.lock().unwrap().clone();
        assert!(seen.is_empty(), "errors while loading: {seen:?}");
        assert!(start.elapsed() < limit, "the report was not ready within {limit:?}");
        std::thread::sleep(Duration::from_millis(50));
    }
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
