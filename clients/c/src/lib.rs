//! C ABI over the allocsvc Rust client: `liballocsvc.so` + `include/allocsvc.h`.
//!
//! Every string crossing the boundary is NUL-terminated UTF-8. Strings returned to C are
//! allocated with the C library's `malloc` (free them with `allocsvc_free` or `free`). No panic
//! crosses the boundary: one becomes `ALLOCSVC_ERR_INTERNAL`. A reply is never cut short: one
//! holding a NUL byte is `ALLOCSVC_ERR_BAD_REPLY` for `allocsvc_query` (a C string cannot hold
//! it) and returned whole, with its length, by `allocsvc_query_len`.

use std::cell::RefCell;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;
use std::time::Duration;

use allocsvc_client::{Client, ClientConfig, Error, Wait};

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
        _ => ALLOCSVC_ERR_INTERNAL,
    }
}

thread_local! {
    /// The error JSON of this thread's last failed open (see `allocsvc_last_error`).
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_last_error(error: &Error) {
    let text = CString::new(error.to_json().to_string()).unwrap_or_default();
    LAST_ERROR.with(|last| *last.borrow_mut() = text);
}

/// A malloc'd copy of `bytes` with a NUL after them; null if out of memory.
fn c_string(bytes: &[u8]) -> *mut c_char {
    let len = bytes.len();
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

/// `Err(BadReply)` if `bytes` hold a NUL: as a C string the reply would end there, silently.
fn without_nul(bytes: &[u8]) -> Result<&[u8], Error> {
    match bytes.iter().position(|&b| b == 0) {
        None => Ok(bytes),
        Some(at) => Err(Error::BadReply(format!(
            "the reply holds a NUL byte at offset {at} of {}: not a C string (allocsvc_query_len \
             returns it whole)",
            bytes.len()
        ))),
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
        Client::open(config).wait()
    }));
    let error = match result {
        Ok(Ok(client)) => return Box::into_raw(Box::new(AllocsvcClient { client })),
        Ok(Err(e)) => e,
        Err(_) => Error::Transport("panic while opening".into()),
    };
    set_last_error(&error);
    error_json(error_json_out, &error);
    ptr::null_mut()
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

/// Send `payload` to `key` through `client`, writing the answer (reply or error JSON) to
/// `reply` and its length to `reply_len`; `whole` returns a reply holding a NUL as it is.
///
/// # Safety
/// As `allocsvc_query_len`.
unsafe fn query(
    client: *const AllocsvcClient,
    key: *const c_char,
    payload: Result<&[u8], Error>,
    reply: *mut *mut c_char,
    reply_len: *mut usize,
    whole: bool,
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
        (*client).client.query_raw(key, payload?).wait()
    }));
    let (status, bytes) = match result {
        Ok(Ok(Ok(bytes))) => match if whole {
            Ok(&bytes[..])
        } else {
            without_nul(&bytes)
        } {
            Ok(text) => (ALLOCSVC_OK, text.to_vec()),
            Err(e) => (status_of(&e), e.to_json().to_string().into_bytes()),
        },
        Ok(Ok(Err(body))) => {
            let error = Error::Service(body);
            (status_of(&error), error.to_json().to_string().into_bytes())
        }
        Ok(Err(e)) => (status_of(&e), e.to_json().to_string().into_bytes()),
        Err(_) => {
            let body = serde_json::json!({"error": {"code": "internal", "message": "panic in liballocsvc"}});
            (ALLOCSVC_ERR_INTERNAL, body.to_string().into_bytes())
        }
    };
    set_out(reply, &bytes);
    if !reply_len.is_null() {
        *reply_len = if (*reply).is_null() { 0 } else { bytes.len() };
    }
    status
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
    let payload = if json.is_null() {
        Err(Error::InvalidArgument("json is NULL".into()))
    } else {
        Ok(CStr::from_ptr(json).to_bytes())
    };
    query(client, key, payload, reply, ptr::null_mut(), false)
}

/// See allocsvc.h.
///
/// # Safety
/// `client` from `allocsvc_open*`; `key` NUL-terminated; `payload` `payload_len` readable bytes
/// (NULL only with length 0); `reply` a valid `char **`; `reply_len` NULL or a valid `size_t *`.
#[no_mangle]
pub unsafe extern "C" fn allocsvc_query_len(
    client: *const AllocsvcClient,
    key: *const c_char,
    payload: *const c_char,
    payload_len: usize,
    reply: *mut *mut c_char,
    reply_len: *mut usize,
) -> c_int {
    let payload = match (payload.is_null(), payload_len) {
        (true, 0) => Ok(&[][..]),
        (true, _) => Err(Error::InvalidArgument("payload is NULL".into())),
        // SAFETY: the caller passes payload_len readable bytes.
        (false, len) => Ok(std::slice::from_raw_parts(payload as *const u8, len)),
    };
    query(client, key, payload, reply, reply_len, true)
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
pub extern "C" fn allocsvc_last_error() -> *const c_char {
    // The CString lives in this thread's slot until the next failed open replaces it.
    LAST_ERROR.with(|last| last.borrow().as_ptr())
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
