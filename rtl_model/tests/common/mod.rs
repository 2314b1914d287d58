//! Helpers shared by rtl_model's integration tests.
// Each test binary uses part of these helpers.
#![allow(dead_code)]

/// A seeded xorshift stall pattern: `bit(p)` is true with probability p / 256.
pub struct Pattern(pub u64);

impl Pattern {
    pub fn bit(&mut self, per_256: u64) -> bool {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % 256 < per_256
    }
}

/// Compares `text` with the golden record `tests/data/<name>` (written first when `CDE_BLESS` is set:
/// re-bless on purpose only). On a difference, panics with `<what> from <path>` and the first three
/// differing lines.
pub fn check_golden(name: &str, text: &str, what: &str) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name);
    if std::env::var("CDE_BLESS").is_ok() {
        std::fs::write(&path, text).unwrap();
    }
    let want = std::fs::read_to_string(&path).unwrap_or_default();
    if want != text {
        let diff: Vec<String> = want
            .lines()
            .zip(text.lines())
            .filter(|(a, b)| a != b)
            .take(3)
            .map(|(a, b)| format!("expected {a}\n     got {b}"))
            .collect();
        panic!("{what} from {} (re-bless on purpose with CDE_BLESS=1):\n{}", path.display(), diff.join("\n"));
    }
}
