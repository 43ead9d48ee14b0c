//! Logging to the importer's `fmi2CallbackLogger`, always with the format `"%s"` so that a `%`
//! in a message reaches the host intact.
//!
//! `logStatusError` is always on (as in the Modelica Reference FMUs); the other categories follow
//! `loggingOn` of `fmi2Instantiate` and then `fmi2SetDebugLogging`.

use std::cell::{Cell, RefCell};
use std::ffi::CString;

use super::sys;

/// The log categories of every FMU of this project (`LogCategories`, in this order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogCategory {
    StatusError = 0,
    StatusWarning = 1,
    Events = 2,
    All = 3,
}

impl LogCategory {
    pub const ALL: [LogCategory; 4] = [
        LogCategory::StatusError,
        LogCategory::StatusWarning,
        LogCategory::Events,
        LogCategory::All,
    ];

    /// The FMI category name, as in `modelDescription.xml`.
    pub fn name(self) -> &'static str {
        crate::xml::LOG_CATEGORIES[self as usize].0
    }

    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    fn c_name(self) -> &'static std::ffi::CStr {
        match self {
            LogCategory::StatusError => c"logStatusError",
            LogCategory::StatusWarning => c"logStatusWarning",
            LogCategory::Events => c"logEvents",
            LogCategory::All => c"logAll",
        }
    }
}

enum Sink {
    /// The importer's callback.
    Host {
        callback: sys::fmi2CallbackLogger,
        env: sys::fmi2ComponentEnvironment,
    },
    /// Messages kept in memory (for a model's own Rust tests).
    Capture(RefCell<Vec<(LogCategory, String)>>),
    Silent,
}

/// The importer's logger as a model sees it. Interior mutability only: one instance is used
/// by one thread at a time (FMI forbids concurrent calls on one instance).
pub struct Logger {
    sink: Sink,
    instance_name: CString,
    enabled: Cell<[bool; 4]>,
    warned: Cell<bool>,
}

// SAFETY: the raw pointers are the importer's callback and its opaque environment, which FMI
// allows to be used from whichever thread calls the instance.
unsafe impl Send for Logger {}

impl Logger {
    pub(crate) fn host(
        callback: sys::fmi2CallbackLogger,
        env: sys::fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Logger {
            sink: Sink::Host { callback, env },
            instance_name: to_cstring(instance_name),
            enabled: Cell::new([true, logging_on, logging_on, logging_on]),
            warned: Cell::new(false),
        }
    }

    /// A logger that keeps every message (all categories on), for tests of a model in Rust.
    pub fn capturing() -> Self {
        Logger {
            sink: Sink::Capture(RefCell::new(Vec::new())),
            instance_name: c"test".to_owned(),
            enabled: Cell::new([true; 4]),
            warned: Cell::new(false),
        }
    }

    /// A logger that drops every message.
    pub fn silent() -> Self {
        Logger {
            sink: Sink::Silent,
            instance_name: c"silent".to_owned(),
            enabled: Cell::new([false; 4]),
            warned: Cell::new(false),
        }
    }

    /// The messages a [`Logger::capturing`] logger received.
    pub fn captured(&self) -> Vec<(LogCategory, String)> {
        match &self.sink {
            Sink::Capture(v) => v.borrow().clone(),
            _ => Vec::new(),
        }
    }

    /// A warning: logged under `logStatusWarning`; the current FMI call returns `fmi2Warning`.
    pub fn warning(&self, message: &str) {
        self.warned.set(true);
        self.log(
            sys::fmi2Status_fmi2Warning,
            LogCategory::StatusWarning,
            message,
        );
    }

    /// An event worth a line (initialization solved, a limit reached, ...): `logEvents`.
    pub fn event(&self, message: &str) {
        self.log(sys::fmi2Status_fmi2OK, LogCategory::Events, message);
    }

    /// Detail: `logAll`.
    pub fn info(&self, message: &str) {
        self.log(sys::fmi2Status_fmi2OK, LogCategory::All, message);
    }

    pub(crate) fn error(&self, message: &str) {
        self.log(sys::fmi2Status_fmi2Error, LogCategory::StatusError, message);
    }

    /// Why a step was discarded (the model ended the simulation): status `fmi2Discard` under
    /// `logStatusWarning`, sent whatever the categories, like an error, since the importer
    /// needs the reason to tell its user why the run stopped.
    pub(crate) fn discard(&self, message: &str) {
        self.emit(
            sys::fmi2Status_fmi2Discard,
            LogCategory::StatusWarning,
            message,
        );
    }

    pub(crate) fn is_enabled(&self, c: LogCategory) -> bool {
        self.enabled.get()[c as usize]
    }

    pub(crate) fn set_enabled(&self, c: LogCategory, on: bool) {
        let mut e = self.enabled.get();
        // Errors stay on: an importer that turns debug logging off still learns why a call failed.
        e[c as usize] = on || c == LogCategory::StatusError;
        self.enabled.set(e);
    }

    pub(crate) fn begin_call(&self) {
        self.warned.set(false);
    }

    pub(crate) fn warned(&self) -> bool {
        self.warned.get()
    }

    fn log(&self, status: sys::fmi2Status, category: LogCategory, message: &str) {
        if self.is_enabled(category) {
            self.emit(status, category, message);
        }
    }

    fn emit(&self, status: sys::fmi2Status, category: LogCategory, message: &str) {
        match &self.sink {
            Sink::Host {
                callback: Some(cb),
                env,
            } => {
                let msg = to_cstring(message);
                // SAFETY: the callback is the importer's fmi2CallbackLogger; every pointer passed
                // is a valid NUL-terminated string alive for the duration of the call, and the
                // format "%s" consumes exactly the one vararg given.
                unsafe {
                    cb(
                        *env,
                        self.instance_name.as_ptr(),
                        status,
                        category.c_name().as_ptr(),
                        c"%s".as_ptr(),
                        msg.as_ptr(),
                    )
                }
            }
            Sink::Host { callback: None, .. } | Sink::Silent => {}
            Sink::Capture(v) => v.borrow_mut().push((category, message.to_string())),
        }
    }
}

/// A C string of `s`, with interior NULs (which C cannot carry) replaced by spaces.
pub(crate) fn to_cstring(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).expect("NULs were replaced")
}
