//! `place-cloud rate export|summarize`: the blind rating sheets exported from real
//! clouds (office1.pcd from ../shared, the committed office_small.ply), filled in a
//! real headless browser (Debian's chromium, driven over W3C WebDriver by a tiny
//! HTTP client), downloaded as CSV and un-blinded into Table 2.
//!
//! Without chromium and chromedriver the browser test skips with a message, unless
//! PLACE_CLOUD_REQUIRE_BROWSER=1 (CI sets it), when it fails.

use crate::util::{repo_cloud, shared_cloud};
use serde_json::{json, Value};
use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_place-cloud"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

// ---- a minimal W3C WebDriver client over std::net ------------------------------

/// `chromedriver` on a free port, and one browser session.
struct Browser {
    driver: Child,
    port: u16,
    session: String,
}

const ELEMENT: &str = "element-6066-11e4-a52e-4f735466cecf";

fn find_program(names: &[&str]) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    for name in names {
        for dir in std::env::split_paths(&path).chain([PathBuf::from("/usr/bin")]) {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// One HTTP/1.1 request with `Connection: close`; the JSON body of the answer.
fn http(port: u16, method: &str, path: &str, body: Option<&Value>) -> Result<Value, String> {
    let mut s = TcpStream::connect(("127.0.0.1", port)).map_err(|e| e.to_string())?;
    s.set_read_timeout(Some(Duration::from_secs(60))).ok();
    let payload = body.map(|b| b.to_string()).unwrap_or_default();
    let req = format!(
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json; \
         charset=utf-8\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{payload}",
        payload.len()
    );
    s.write_all(req.as_bytes()).map_err(|e| e.to_string())?;
    // Read the head, then exactly Content-Length bytes (chromedriver may keep the
    // connection open), or chunks, or to the end.
    let mut raw = Vec::new();
    let mut buf = [0u8; 8192];
    let split = loop {
        if let Some(i) = raw.windows(4).position(|w| w == b"\r\n\r\n") {
            break i;
        }
        let n = s.read(&mut buf).map_err(|e| e.to_string())?;
        if n == 0 {
            return Err("connection closed before the HTTP head ended".into());
        }
        raw.extend_from_slice(&buf[..n]);
    };
    let head = String::from_utf8_lossy(&raw[..split]).to_ascii_lowercase();
    let mut body = raw[split + 4..].to_vec();
    let length = head.lines().find_map(|l| {
        l.strip_prefix("content-length:")
            .and_then(|v| v.trim().parse::<usize>().ok())
    });
    let chunked =
        head.contains("transfer-encoding: chunked") || head.contains("transfer-encoding:chunked");
    let complete = |b: &[u8]| match length {
        Some(n) => b.len() >= n,
        None if chunked => b.windows(5).any(|w| w == b"0\r\n\r\n"),
        None => false,
    };
    while !complete(&body) {
        let n = s.read(&mut buf).map_err(|e| e.to_string())?;
        if n == 0 {
            break;
        }
        body.extend_from_slice(&buf[..n]);
    }
    if chunked {
        let mut out = Vec::new();
        let mut rest = &body[..];
        loop {
            let nl = rest
                .windows(2)
                .position(|w| w == b"\r\n")
                .ok_or("bad chunk")?;
            let size = usize::from_str_radix(String::from_utf8_lossy(&rest[..nl]).trim(), 16)
                .map_err(|e| e.to_string())?;
            if size == 0 {
                break;
            }
            out.extend_from_slice(&rest[nl + 2..nl + 2 + size]);
            rest = &rest[nl + 2 + size + 2..];
        }
        body = out;
    }
    let v: Value = serde_json::from_slice(&body)
        .map_err(|e| format!("{e}: {}", String::from_utf8_lossy(&body)))?;
    if let Some(err) = v["value"].get("error") {
        return Err(format!("{method} {path}: {err} {}", v["value"]["message"]));
    }
    Ok(v["value"].clone())
}

impl Browser {
    fn start(chromedriver: &Path, profile: &Path, downloads: &Path) -> Browser {
        let port = {
            let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
            l.local_addr().unwrap().port()
        };
        let driver = Command::new(chromedriver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver starts");
        let mut b = Browser {
            driver,
            port,
            session: String::new(),
        };
        let t = Instant::now();
        while http(port, "GET", "/status", None).is_err() {
            assert!(
                t.elapsed() < Duration::from_secs(20),
                "chromedriver did not answer"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {
                "args": ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                         "--no-first-run", "--disable-background-networking",
                         "--disable-component-update", "--disable-sync",
                         "--disable-dev-shm-usage",
                         format!("--user-data-dir={}", profile.display())],
                "prefs": {
                    "download.default_directory": downloads.display().to_string(),
                    "download.prompt_for_download": false,
                    "download.directory_upgrade": true,
                    "safebrowsing.enabled": false
                }
            }
        }}});
        let v = http(port, "POST", "/session", Some(&caps)).expect("a browser session");
        b.session = v["sessionId"].as_str().expect("a session id").to_string();
        b
    }

    fn cmd(&self, method: &str, rel: &str, body: Value) -> Value {
        let path = format!("/session/{}{rel}", self.session);
        let body = (method == "POST").then_some(body);
        http(self.port, method, &path, body.as_ref()).unwrap_or_else(|e| panic!("{e}"))
    }

    fn goto(&self, url: &str) {
        self.cmd("POST", "/url", json!({ "url": url }));
    }

    fn element(&self, css: &str) -> String {
        let v = self.cmd(
            "POST",
            "/element",
            json!({"using": "css selector", "value": css}),
        );
        match v[ELEMENT].as_str() {
            Some(id) => id.to_string(),
            None => panic!("no element {css}: {v}"),
        }
    }

    fn click(&self, css: &str) {
        let e = self.element(css);
        self.cmd("POST", &format!("/element/{e}/click"), json!({}));
    }

    fn type_text(&self, css: &str, text: &str) {
        let e = self.element(css);
        self.cmd(
            "POST",
            &format!("/element/{e}/value"),
            json!({ "text": text }),
        );
    }

    fn script(&self, js: &str) -> Value {
        self.cmd("POST", "/execute/sync", json!({"script": js, "args": []}))
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        if !self.session.is_empty() {
            let _ = http(
                self.port,
                "DELETE",
                &format!("/session/{}", self.session),
                None,
            );
        }
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

/// Waits for a finished download (no `.crdownload`) not in `seen`.
fn wait_download(dir: &Path, seen: &[PathBuf]) -> PathBuf {
    let t = Instant::now();
    loop {
        let files: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        let busy = files
            .iter()
            .any(|p| p.to_string_lossy().ends_with(".crdownload"));
        if let Some(p) = files
            .iter()
            .find(|p| p.extension().is_some_and(|e| e == "csv") && !seen.contains(p))
        {
            if !busy {
                return p.clone();
            }
        }
        assert!(
            t.elapsed() < Duration::from_secs(20),
            "no CSV downloaded into {} ({files:?})",
            dir.display()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

// ---- the tests ---------------------------------------------------------------

fn browser_programs() -> Option<(PathBuf, PathBuf)> {
    let chromium = find_program(&["chromium", "chromium-browser", "google-chrome"]);
    let driver = find_program(&["chromedriver"]);
    match (chromium, driver) {
        (Some(c), Some(d)) => Some((c, d)),
        _ => {
            let msg = "chromium and chromedriver are needed for the rating-sheet browser test \
                       (apt-get install chromium chromium-driver)";
            if std::env::var("PLACE_CLOUD_REQUIRE_BROWSER").as_deref() == Ok("1") {
                panic!("{msg}; PLACE_CLOUD_REQUIRE_BROWSER=1 forbids skipping");
            }
            eprintln!("skipped: {msg}");
            None
        }
    }
}

/// What rater `r` ticks: object `k` of the arrangement at letter index `li` of sheet
/// `s` (a pattern that differs per rater, letter and sheet).
fn ticks(r: usize, s: usize, li: usize, k: usize) -> bool {
    !(k + 2 * li + r + s).is_multiple_of(3)
}

/// The score rater `r` gives the arrangement at letter index `li` of sheet `s`.
fn score(r: usize, s: usize, li: usize) -> u8 {
    ((3 * li + 2 * r + s) % 6) as u8
}

#[test]
fn sheets_filled_in_headless_chromium_summarize_to_what_was_ticked() {
    let clock = Instant::now();
    let tmp = tempfile::tempdir().unwrap();
    let bench = tmp.path().join("bench");
    let o = run(&["synth", "--rooms", "3", "--out", bench.to_str().unwrap()]);
    assert!(o.status.success(), "synth: {}", text(&o.stderr));
    let synth_s = clock.elapsed().as_secs_f64();

    let mut scans = Vec::new();
    if let Some(p) = shared_cloud("pcl/office1.pcd") {
        scans.push(p);
    }
    scans.push(repo_cloud("office_small.ply"));
    let sheet_dir = tmp.path().join("sheet");
    let mut args: Vec<String> = vec!["rate".into(), "export".into(), "--scans".into()];
    args.extend(scans.iter().map(|p| p.display().to_string()));
    args.extend(
        [
            "--objects",
            "monitor,keyboard,book:2",
            "--methods",
            "dp,fmm,height",
            "--train",
            bench.to_str().unwrap(),
            "--out",
            sheet_dir.to_str().unwrap(),
            "--seed",
            "3",
        ]
        .map(String::from),
    );
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = run(&argv);
    assert!(o.status.success(), "rate export: {}", text(&o.stderr));
    let export_s = clock.elapsed().as_secs_f64() - synth_s;

    let key: Value =
        serde_json::from_str(&std::fs::read_to_string(sheet_dir.join("key.json")).unwrap())
            .unwrap();
    assert_eq!(key["methods"], json!(["dp", "fmm", "height"]));
    let sheets = key["sheets"].as_array().unwrap();
    assert_eq!(sheets.len(), scans.len());
    assert!(sheet_dir.join("README.txt").is_file());
    let n_objects = 4;
    for s in sheets {
        let html = std::fs::read_to_string(sheet_dir.join(s["file"].as_str().unwrap())).unwrap();
        // Blind: no method name, nor words like "method" or "human", outside the
        // image data; every arrangement rendered as an embedded PNG.
        assert_eq!(
            place_cloud::rating::revealing_words_in(&html),
            Vec::<String>::new(),
            "{}",
            s["file"]
        );
        assert_eq!(html.matches("<section data-letter").count(), 3);
        assert!(
            html.matches("src=\"data:image/png;base64,iVBORw0KGgo")
                .count()
                >= 3
        );
        assert_eq!(html.matches("type=\"checkbox\"").count(), 3 * n_objects);
        assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
        let letters: Vec<&str> = s["letters"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| l["letter"].as_str().unwrap())
            .collect();
        assert_eq!(letters, ["A", "B", "C"]);
    }

    // The export and its blindness are checked above with or without a browser.
    let Some((_chromium, chromedriver)) = browser_programs() else {
        return;
    };
    // Two raters fill every sheet in the browser and download the CSVs.
    let raters = ["Ana, K.", "Ben"];
    let mut csvs: Vec<PathBuf> = Vec::new();
    // expected[(method, sheet)] = (ticked, labels, score sum, scores)
    let methods = ["dp", "fmm", "height"];
    let mut expected = vec![vec![(0usize, 0usize, 0.0f64, 0usize); sheets.len()]; 3];
    for (r, rater) in raters.iter().enumerate() {
        let downloads = tmp.path().join(format!("downloads-{r}"));
        let profile = tmp.path().join(format!("profile-{r}"));
        std::fs::create_dir_all(&downloads).unwrap();
        let browser = Browser::start(&chromedriver, &profile, &downloads);
        let mut seen = Vec::new();
        for (si, s) in sheets.iter().enumerate() {
            let file = sheet_dir.join(s["file"].as_str().unwrap());
            browser.goto(&format!("file://{}", file.display()));
            if r == 0 && si == 0 {
                // No name, no download: the page asks for it.
                browser.click("#download");
                let status =
                    browser.script("return document.getElementById('status').textContent;");
                assert!(
                    status.as_str().unwrap().contains("Please type your name"),
                    "{status}"
                );
            }
            browser.type_text("#rater", rater);
            for (li, l) in s["letters"].as_array().unwrap().iter().enumerate() {
                let letter = l["letter"].as_str().unwrap();
                let m = methods.iter().position(|x| *x == l["method"]).unwrap();
                for k in 0..n_objects {
                    let id = format!("ok-{letter}-{k}");
                    let disabled = browser
                        .script(&format!("return document.getElementById('{id}').disabled;"));
                    let tick = ticks(r, si, li, k) && disabled == json!(false);
                    if tick {
                        browser.click(&format!("#{id}"));
                    }
                    expected[m][si].0 += tick as usize;
                    expected[m][si].1 += 1;
                }
                if r == 1 && si + 1 == sheets.len() && li == 2 {
                    continue; // Ben leaves the last arrangement unscored.
                }
                let sc = score(r, si, li);
                browser.click(&format!("#score-{letter}-{sc}"));
                expected[m][si].2 += sc as f64;
                expected[m][si].3 += 1;
            }
            browser.click("#download");
            let got = wait_download(&downloads, &seen);
            seen.push(got.clone());
            // The download is the CSV the page shows.
            let shown = browser.script("return document.getElementById('csv').textContent;");
            let csv = std::fs::read_to_string(&got).unwrap();
            assert_eq!(csv, shown.as_str().unwrap());
            assert_eq!(csv.lines().count(), 1 + 3 * n_objects);
            assert!(csv.contains("\"Ana, K.\"") || r == 1, "{csv}");
            if r == 1 && si + 1 == sheets.len() {
                // The unscored arrangement's lines end with an empty score.
                assert_eq!(
                    csv.lines().filter(|l| l.ends_with(',')).count(),
                    n_objects,
                    "{csv}"
                );
            }
            csvs.push(got);
        }
    }
    let browser_s = clock.elapsed().as_secs_f64() - synth_s - export_s;

    let mut args = vec!["rate", "summarize", sheet_dir.to_str().unwrap()];
    args.extend(csvs.iter().map(|p| p.to_str().unwrap()));
    let mut json_args = args.clone();
    json_args.push("--json");
    let o = run(&json_args);
    assert!(o.status.success(), "rate summarize: {}", text(&o.stderr));
    let table: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(table["raters"], json!(["Ana, K.", "Ben"]));
    for (m, _) in methods.iter().enumerate() {
        let (mut co_sum, mut sc_sum) = (0.0, 0.0);
        for si in 0..sheets.len() {
            let (t, n, ss, ns) = expected[m][si];
            let cell = &table["cells"][m][si];
            let co = 100.0 * t as f64 / n as f64;
            let sc = ss / ns as f64;
            assert!(
                (cell["co"].as_f64().unwrap() - co).abs() < 1e-9,
                "{m} {si}: {cell}"
            );
            assert!(
                (cell["sc"].as_f64().unwrap() - sc).abs() < 1e-9,
                "{m} {si}: {cell}"
            );
            assert_eq!(cell["labels"], json!(n));
            co_sum += co;
            sc_sum += sc;
        }
        let avg = &table["average"][m];
        let k = sheets.len() as f64;
        assert!((avg["co"].as_f64().unwrap() - co_sum / k).abs() < 1e-9);
        assert!((avg["sc"].as_f64().unwrap() - sc_sum / k).abs() < 1e-9);
    }
    assert_eq!(
        table["agreement"]["label_items"],
        json!(3 * n_objects * sheets.len())
    );
    let o = run(&args);
    assert!(o.status.success());
    let out = text(&o.stdout);
    assert!(
        out.contains("Table 2") && out.contains("Krippendorff"),
        "{out}"
    );
    eprintln!(
        "rate browser test: synth {synth_s:.1} s, export {export_s:.1} s ({} scans), browser \
         {browser_s:.1} s, total {:.1} s\n{out}",
        sheets.len(),
        clock.elapsed().as_secs_f64()
    );

    // A rating for a letter the key does not have is refused, naming file and line.
    let bad = tmp.path().join("bad.csv");
    let csv = std::fs::read_to_string(&csvs[0]).unwrap();
    let mut lines: Vec<String> = csv.lines().map(String::from).collect();
    lines[2] = lines[2]
        .replacen(",A,", ",Q,", 1)
        .replacen(",B,", ",Q,", 1)
        .replacen(",C,", ",Q,", 1);
    std::fs::write(&bad, lines.join("\n")).unwrap();
    let o = run(&[
        "rate",
        "summarize",
        sheet_dir.to_str().unwrap(),
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("bad.csv") && err.contains("line 3") && err.contains("\"Q\""),
        "{err}"
    );
}

#[test]
fn export_names_the_methods_that_need_training() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sheet");
    let cloud = repo_cloud("office_small.ply");
    let o = run(&[
        "rate",
        "export",
        "--scans",
        cloud.to_str().unwrap(),
        "--objects",
        "laptop",
        "--methods",
        "dp,height,dp+obj",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("height, dp+obj") && err.contains("--train DIR"),
        "{err}"
    );
    assert!(!out.exists());
    let o = run(&[
        "rate",
        "export",
        "--scans",
        cloud.to_str().unwrap(),
        "--objects",
        "laptop",
        "--methods",
        "dp,nope",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("unknown method 'nope'"));
}

#[test]
fn a_bad_scan_is_reported_and_the_other_sheets_are_written() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sheet");
    let bad = tmp.path().join("broken.ply");
    std::fs::write(
        &bad,
        "ply\nformat ascii 1.0\nelement vertex 5\nend_header\n1 2\n",
    )
    .unwrap();
    let cloud = repo_cloud("office_small.ply");
    let o = run(&[
        "rate",
        "export",
        "--scans",
        cloud.to_str().unwrap(),
        bad.to_str().unwrap(),
        "--objects",
        "laptop",
        "--methods",
        "dp",
        "--out",
        out.to_str().unwrap(),
    ]);
    // Each scan is isolated (issue 14): the bad one is reported, the good one's
    // sheet and the key are written, and the exit status says one failed.
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("broken.ply"), "{err}");
    // Its line names the file once and says the problem once.
    let line = err.lines().find(|l| l.contains("broken.ply")).unwrap();
    assert_eq!(line.matches("broken.ply").count(), 1, "{err}");
    assert!(text(&o.stdout).contains("failed: "), "{}", text(&o.stdout));
    // A manifest's missing scan (`--scans` refuses it before any work).
    let manifest = tmp.path().join("manifest.txt");
    std::fs::write(&manifest, "missing.pcd\n").unwrap();
    let o = run(&[
        "rate",
        "export",
        "--manifest",
        manifest.to_str().unwrap(),
        "--objects",
        "laptop",
        "--methods",
        "dp",
        "--out",
        tmp.path().join("m").to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    let line = err.lines().find(|l| l.contains("rate export:")).unwrap();
    assert_eq!(line.matches("missing.pcd").count(), 1, "{err}");
    assert_eq!(line.matches("No such file").count(), 1, "{err}");
    let mut left: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["README.txt", "key.json", "office_small.html"]);
    let key: Value = serde_json::from_slice(&std::fs::read(out.join("key.json")).unwrap()).unwrap();
    assert_eq!(key["sheets"].as_array().unwrap().len(), 1);
    // With no good scan, nothing is written.
    let o = run(&[
        "rate",
        "export",
        "--scans",
        bad.to_str().unwrap(),
        "--objects",
        "laptop",
        "--methods",
        "dp",
        "--out",
        tmp.path().join("none").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(!tmp.path().join("none").exists());
}
