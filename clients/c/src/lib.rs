//! C ABI over the allocsvc Rust client: `liballocsvc.so` + `include/allocsvc.h`.
//!
//! Every string crossing the boundary is NUL-terminated UTF-8. Strings returned to C are
//! allocated with the C library's `malloc` (free them with `allocsvc_free` or `free`). No panic
//! crosses the boundary: one becomes `ALLOCSVC_ERR_INTERNAL`.

use std::ffi::{c_char, c_int, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;
use std::time::Duration;

use allocsvc_client::{Client, ClientConfig, Error};

pub const ALLOCSVC_OK: c_int = 0;
pub const ALLOCSVC_ERR_SERVICE: c_int = 1;
pub const ALLOCSVC_ERR_TIMEOUT: c_int = 2;
pub const ALLOCSVC_ERR_NO_SERVICE: c_int = 3;
pub const ALLOCSVC_ERR_TRANSPORT: c_int = 4;
pub const ALLOCSVC_ERR_BAD_REPLY: c_int = 5;
pub const ALLOCSVC_ERR_INVALID_ARGUMENT: c_int = 6;
pub const ALLOCSVC_ERR_INTERNAL: c_int = 7;

extern "C" {
    fn malloc(size: usize) -> *mut c_void;
    fn free(ptr: *mut c_void);
}

/// Opaque handle: a client session.
pub struct AllocsvcClient {
    client: Client,
}

fn status_of(error: &Error) -> c_int {
    match error {
        Error::Service(_) => ALLOCSVC_ERR_SERVICE,
        Error::Timeout(_) => ALLOCSVC_ERR_TIMEOUT,
        Error::NoService(_) => ALLOCSVC_ERR_NO_SERVICE,
        Error::Transport(_) => ALLOCSVC_ERR_TRANSPORT,
        Error::BadReply(_) => ALLOCSVC_ERR_BAD_REPLY,
        Error::InvalidArgument(_) => ALLOCSVC_ERR_INVALID_ARGUMENT,
    }
}

/// A malloc'd, NUL-terminated copy of `bytes` (a NUL inside is cut there); null if out of memory.
fn c_string(bytes: &[u8]) -> *mut c_char {
    let len = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    // SAFETY: malloc returns len + 1 writable bytes or null.
    unsafe {
        let out = malloc(len + 1) as *mut u8;
        if !out.is_null() {
            ptr::copy_nonoverlapping(bytes.as_ptr(), out, len);
            *out.add(len) = 0;
        }
        out as *mut c_char
    }
}

fn set_out(out: *mut *mut c_char, bytes: &[u8]) {
    if !out.is_null() {
        // SAFETY: the caller passes a valid char** (or null, checked).
        unsafe { *out = c_string(bytes) };
    }
}

fn error_json(out: *mut *mut c_char, error: &Error) -> c_int {
    set_out(out, error.to_json().to_string().as_bytes());
    status_of(error)
}

unsafe fn str_arg<'a>(p: *const c_char, name: &str) -> Result<&'a str, Error> {
    if p.is_null() {
        return Err(Error::InvalidArgument(format!("{name} is NULL")));
    }
    CStr::from_ptr(p)
        .to_str()
        .map_err(|_| Error::InvalidArgument(format!("{name} is not UTF-8")))
}

/// See allocsvc.h.
///
/// # Safety
/// `endpoint` and `prefix` NUL-terminated or NULL; `error_json` NULL or a valid `char **`.
#[no_mangle]
pub unsafe extern "C" fn allocsvc_open_ex(
    endpoint: *const c_char,
    prefix: *const c_char,
    timeout_ms: u32,
    retries: u32,
    error_json_out: *mut *mut c_char,
) -> *mut AllocsvcClient {
    if !error_json_out.is_null() {
        *error_json_out = ptr::null_mut();
    }
    let result = catch_unwind(AssertUnwindSafe(|| {
        let endpoint = str_arg(endpoint, "endpoint")?;
        let mut config = ClientConfig::new(endpoint);
        if !prefix.is_null() {
            config.prefix = str_arg(prefix, "prefix")?.trim_matches('/').to_owned();
        }
        if timeout_ms > 0 {
            config.timeout = Duration::from_millis(u64::from(timeout_ms));
        }
        config.retries = retries;
        Client::open(config)
    }));
    match result {
        Ok(Ok(client)) => Box::into_raw(Box::new(AllocsvcClient { client })),
        Ok(Err(e)) => {
            error_json(error_json_out, &e);
            ptr::null_mut()
        }
        Err(_) => {
            error_json(
                error_json_out,
                &Error::Transport("panic while opening".into()),
            );
            ptr::null_mut()
        }
    }
}

/// See allocsvc.h.
///
/// # Safety
/// `endpoint` NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn allocsvc_open(
    endpoint: *const c_char,
    timeout_ms: u32,
) -> *mut AllocsvcClient {
    allocsvc_open_ex(endpoint, ptr::null(), timeout_ms, 2, ptr::null_mut())
}

/// See allocsvc.h.
///
/// # Safety
/// `client` from `allocsvc_open*`; `key` NUL-terminated; `json` NUL-terminated (may be empty);
/// `reply` a valid `char **`.
#[no_mangle]
pub unsafe extern "C" fn allocsvc_query(
    client: *const AllocsvcClient,
    key: *const c_char,
    json: *const c_char,
    reply: *mut *mut c_char,
) -> c_int {
    if reply.is_null() {
        return ALLOCSVC_ERR_INVALID_ARGUMENT;
    }
    *reply = ptr::null_mut();
    let result = catch_unwind(AssertUnwindSafe(|| {
        if client.is_null() {
            return Err(Error::InvalidArgument("client is NULL".into()));
        }
        let key = str_arg(key, "key")?;
        if json.is_null() {
            return Err(Error::InvalidArgument("json is NULL".into()));
        }
        let payload = CStr::from_ptr(json).to_bytes();
        (*client).client.query_raw(key, payload)
    }));
    match result {
        Ok(Ok(Ok(bytes))) => {
            set_out(reply, &bytes);
            ALLOCSVC_OK
        }
        Ok(Ok(Err(body))) => error_json(reply, &Error::Service(body)),
        Ok(Err(e)) => error_json(reply, &e),
        Err(_) => {
            let body = serde_json::json!({"error": {"code": "internal", "message": "panic in liballocsvc"}});
            set_out(reply, body.to_string().as_bytes());
            ALLOCSVC_ERR_INTERNAL
        }
    }
}

/// See allocsvc.h.
///
/// # Safety
/// `s` NULL or returned by this library.
#[no_mangle]
pub unsafe extern "C" fn allocsvc_free(s: *mut c_char) {
    if !s.is_null() {
        free(s as *mut c_void);
    }
}

/// See allocsvc.h.
///
/// # Safety
/// `client` NULL or from `allocsvc_open*`, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn allocsvc_close(client: *mut AllocsvcClient) {
    if !client.is_null() {
        let boxed = Box::from_raw(client);
        let _ = catch_unwind(AssertUnwindSafe(|| boxed.client.close()));
    }
}

/// See allocsvc.h.
#[no_mangle]
pub extern "C" fn allocsvc_status_name(status: c_int) -> *const c_char {
    let name: &'static [u8] = match status {
        ALLOCSVC_OK => b"ok\0",
        ALLOCSVC_ERR_SERVICE => b"service_error\0",
        ALLOCSVC_ERR_TIMEOUT => b"timeout\0",
        ALLOCSVC_ERR_NO_SERVICE => b"no_service\0",
        ALLOCSVC_ERR_TRANSPORT => b"transport\0",
        ALLOCSVC_ERR_BAD_REPLY => b"bad_reply\0",
        ALLOCSVC_ERR_INVALID_ARGUMENT => b"invalid_argument\0",
        ALLOCSVC_ERR_INTERNAL => b"internal\0",
        _ => b"unknown\0",
    };
    name.as_ptr() as *const c_char
}

/// See allocsvc.h.
#[no_mangle]
pub extern "C" fn allocsvc_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr() as *const c_char
}
