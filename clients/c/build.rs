//! liballocsvc.so: SONAME liballocsvc.so.<major> and the exported symbols of allocsvc.map (a
//! symbol version per ABI), and a check that include/allocsvc.h states this crate's version.

use std::path::Path;

fn main() {
    let dir = env!("CARGO_MANIFEST_DIR");
    let major = env!("CARGO_PKG_VERSION_MAJOR");
    println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,liballocsvc.so.{major}");
    let map = Path::new(dir).join("allocsvc.map");
    println!(
        "cargo:rustc-cdylib-link-arg=-Wl,--version-script={}",
        map.display()
    );
    println!("cargo:rerun-if-changed=allocsvc.map");
    println!("cargo:rerun-if-changed=include/allocsvc.h");
    let header = std::fs::read_to_string(Path::new(dir).join("include/allocsvc.h"))
        .expect("include/allocsvc.h is readable");
    for (name, value) in [
        ("ALLOCSVC_VERSION_MAJOR", env!("CARGO_PKG_VERSION_MAJOR")),
        ("ALLOCSVC_VERSION_MINOR", env!("CARGO_PKG_VERSION_MINOR")),
        ("ALLOCSVC_VERSION_PATCH", env!("CARGO_PKG_VERSION_PATCH")),
    ] {
        let line = format!("#define {name} {value}\n");
        assert!(
            header.contains(&line),
            "include/allocsvc.h must say `{}`",
            line.trim()
        );
    }
    let full = format!(
        "#define ALLOCSVC_VERSION \"{}\"\n",
        env!("CARGO_PKG_VERSION")
    );
    assert!(
        header.contains(&full),
        "include/allocsvc.h must say `{}`",
        full.trim()
    );
}
