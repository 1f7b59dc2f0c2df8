//! The committed C header `include/erythro.h` is what cbindgen makes of the crate now.
//!
//! `ERYTHRO_BLESS=1 cargo test --release -p erythro-capi --test header` rewrites it.

use std::path::Path;

#[test]
fn committed_header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    // Parsing src/lib.rs and the modules it declares needs no `cargo metadata` call.
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/lib.rs"))
        .generate()
        .expect("cbindgen cannot parse the crate");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let generated = String::from_utf8(generated).expect("the header is UTF-8");
    let path = dir.join("include/erythro.h");
    if std::env::var_os("ERYTHRO_BLESS").is_some() {
        std::fs::write(&path, &generated).expect("cannot write include/erythro.h");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "{} is out of date; regenerate it with\n  ERYTHRO_BLESS=1 cargo test --release -p erythro-capi --test header\n(first differing line: {:?})",
        path.display(),
        committed
            .lines()
            .zip(generated.lines())
            .find(|(a, b)| a != b)
            .map(|(_, b)| b)
    );
}
