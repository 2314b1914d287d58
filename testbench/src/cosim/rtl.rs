//! A Verilated design loaded from its shared library (`verilate::build`), behind the C ABI of
//! `shim.cpp`: signals found by scope and name, read and written by handle.

use libloading::{Library, Symbol};
use std::ffi::{c_char, c_int, c_void, CString};
use std::path::Path;

type NewFn = unsafe extern "C" fn() -> *mut c_void;
type FreeFn = unsafe extern "C" fn(*mut c_void);
type FindFn = unsafe extern "C" fn(*mut c_void, *const c_char, *const c_char, *mut c_int) -> c_int;
type ScopesFn = unsafe extern "C" fn(*mut c_void, *mut c_char, usize) -> usize;
type GetFn = unsafe extern "C" fn(*mut c_void, c_int) -> u64;
type GetWordFn = unsafe extern "C" fn(*mut c_void, c_int, c_int) -> u32;
type GetManyFn = unsafe extern "C" fn(*mut c_void, *const c_int, c_int, *mut u64);
type SetFn = unsafe extern "C" fn(*mut c_void, c_int, u64);
type SetWordFn = unsafe extern "C" fn(*mut c_void, c_int, c_int, u32);
type ClkFn = unsafe extern "C" fn(*mut c_void, c_int);
type EvalFn = unsafe extern "C" fn(*mut c_void);
type TraceOpenFn = unsafe extern "C" fn(*mut c_void, *const c_char) -> c_int;
type SetTimeFn = unsafe extern "C" fn(*mut c_void, u64);

/// The functions of one loaded library.
struct Api {
    free: FreeFn,
    find: FindFn,
    scopes: ScopesFn,
    get: GetFn,
    get_word: GetWordFn,
    get_many: GetManyFn,
    set: SetFn,
    set_word: SetWordFn,
    clk: ClkFn,
    eval: EvalFn,
    trace_open: TraceOpenFn,
    trace_close: EvalFn,
    set_time: SetTimeFn,
}

/// A signal of the design: its handle and width.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Handle {
    pub(crate) id: c_int,
    /// Width in bits.
    pub width: u32,
}

/// One instance of a Verilated design. Not `Send`: Verilator's context is used from one thread.
pub struct Rtl {
    api: Api,
    inst: *mut c_void,
    // Dropped last: the functions above point into it.
    _lib: Library,
}

impl Rtl {
    /// Loads the library at `path` and creates an instance of its design (in Verilator's initial
    /// state; the caller resets it).
    pub fn load(path: &Path) -> Result<Rtl, String> {
        // SAFETY: the library is one `verilate::build` made from shim.cpp, whose symbols have the
        // signatures declared above; nothing runs at load time except C++ static constructors.
        unsafe {
            let lib = Library::new(path).map_err(|e| format!("cannot load {}: {e}", path.display()))?;
            macro_rules! sym {
                ($name:literal, $t:ty) => {{
                    let s: Symbol<$t> = lib.get($name).map_err(|e| format!("{}: {e}", path.display()))?;
                    *s
                }};
            }
            let new: NewFn = sym!(b"cde_rtl_new\0", NewFn);
            let api = Api {
                free: sym!(b"cde_rtl_free\0", FreeFn),
                find: sym!(b"cde_rtl_find\0", FindFn),
                scopes: sym!(b"cde_rtl_scopes\0", ScopesFn),
                get: sym!(b"cde_rtl_get\0", GetFn),
                get_word: sym!(b"cde_rtl_get_word\0", GetWordFn),
                get_many: sym!(b"cde_rtl_get_many\0", GetManyFn),
                set: sym!(b"cde_rtl_set\0", SetFn),
                set_word: sym!(b"cde_rtl_set_word\0", SetWordFn),
                clk: sym!(b"cde_rtl_clk\0", ClkFn),
                eval: sym!(b"cde_rtl_eval\0", EvalFn),
                trace_open: sym!(b"cde_rtl_trace_open\0", TraceOpenFn),
                trace_close: sym!(b"cde_rtl_trace_close\0", EvalFn),
                set_time: sym!(b"cde_rtl_set_time\0", SetTimeFn),
            };
            let inst = new();
            if inst.is_null() {
                return Err(format!("{}: cannot create the design", path.display()));
            }
            Ok(Rtl { api, inst, _lib: lib })
        }
    }

    /// The public signal `name` in `scope` (Verilator's scope names: `TOP` holds the top's ports,
    /// `cde_decoder.fetch` an instance), if there is one.
    pub fn find(&mut self, scope: &str, name: &str) -> Option<Handle> {
        let (s, n) = (CString::new(scope).ok()?, CString::new(name).ok()?);
        let mut w: c_int = 0;
        // SAFETY: inst is live; the strings are NUL-terminated.
        let id = unsafe { (self.api.find)(self.inst, s.as_ptr(), n.as_ptr(), &mut w) };
        (id >= 0).then_some(Handle { id, width: w.max(1) as u32 })
    }

    /// Every scope's name.
    pub fn scopes(&self) -> Vec<String> {
        // SAFETY: the first call asks for the length, the second fills a buffer of that length.
        unsafe {
            let n = (self.api.scopes)(self.inst, std::ptr::null_mut(), 0);
            let mut buf = vec![0u8; n];
            (self.api.scopes)(self.inst, buf.as_mut_ptr() as *mut c_char, n);
            let s = String::from_utf8_lossy(&buf[..n.saturating_sub(1)]).to_string();
            s.lines().map(str::to_string).collect()
        }
    }

    /// The low 64 bits of a signal.
    #[inline]
    pub fn get(&self, h: Handle) -> u64 {
        // SAFETY: handles come from `find` on this instance.
        unsafe { (self.api.get)(self.inst, h.id) }
    }

    /// A signal up to 128 bits wide.
    pub fn get_wide(&self, h: Handle) -> u128 {
        let mut v = 0u128;
        for k in 0..h.width.div_ceil(32).min(4) {
            // SAFETY: k is within the signal's words.
            let w = unsafe { (self.api.get_word)(self.inst, h.id, k as c_int) };
            v |= (w as u128) << (32 * k);
        }
        v
    }

    /// Several signals at once (low 64 bits each) into `out`.
    #[inline]
    pub fn get_many(&self, ids: &[c_int], out: &mut [u64]) {
        let n = ids.len().min(out.len());
        // SAFETY: both buffers hold n elements; the ids come from `find`.
        unsafe { (self.api.get_many)(self.inst, ids.as_ptr(), n as c_int, out.as_mut_ptr()) }
    }

    /// Drives an input of at most 64 bits.
    #[inline]
    pub fn set(&mut self, h: Handle, v: u64) {
        // SAFETY: as `get`.
        unsafe { (self.api.set)(self.inst, h.id, v) }
    }

    /// Drives an input up to 128 bits wide.
    pub fn set_wide(&mut self, h: Handle, v: u128) {
        if h.width <= 64 {
            return self.set(h, v as u64);
        }
        for k in 0..h.width.div_ceil(32).min(4) {
            // SAFETY: k is within the signal's words.
            unsafe { (self.api.set_word)(self.inst, h.id, k as c_int, (v >> (32 * k)) as u32) }
        }
    }

    /// Sets the top's `clk` input.
    #[inline]
    pub fn clk(&mut self, level: bool) {
        // SAFETY: inst is live.
        unsafe { (self.api.clk)(self.inst, level as c_int) }
    }

    /// Evaluates the design (and dumps a VCD sample when tracing).
    #[inline]
    pub fn eval(&mut self) {
        // SAFETY: inst is live.
        unsafe { (self.api.eval)(self.inst) }
    }

    /// Sets the time the next VCD samples carry.
    pub fn set_time(&mut self, t: u64) {
        // SAFETY: inst is live.
        unsafe { (self.api.set_time)(self.inst, t) }
    }

    /// Starts a VCD of the whole design at `path` (trace builds only): false if it cannot.
    pub fn trace_open(&mut self, path: &Path) -> bool {
        let Ok(p) = CString::new(path.to_string_lossy().as_bytes()) else { return false };
        // SAFETY: inst is live; p is NUL-terminated.
        unsafe { (self.api.trace_open)(self.inst, p.as_ptr()) == 1 }
    }

    /// Ends the VCD.
    pub fn trace_close(&mut self) {
        // SAFETY: inst is live.
        unsafe { (self.api.trace_close)(self.inst) }
    }
}

impl Drop for Rtl {
    fn drop(&mut self) {
        // SAFETY: inst was created by this library's cde_rtl_new and is freed once.
        unsafe { (self.api.free)(self.inst) }
    }
}
