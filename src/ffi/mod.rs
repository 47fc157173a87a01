//! The two faces the library shows to hosts: the project's C API and FMI 2.0 Co-Simulation.
//! Neither lets a panic unwind across the boundary or hands out a NaN; every failure is a
//! status plus a message.

pub mod capi;
pub mod fmi2;

/// Keep this shared library mapped once a host has created something from it.
///
/// Each solver owns a thread pool whose workers finish asynchronously after the solver is
/// dropped; a host that frees the last instance and at once dlclose()s the library (fmpy does)
/// could otherwise unmap code those threads still run. Re-opening ourselves with RTLD_NODELETE
/// (and RTLD_NOLOAD: nothing new is loaded) marks the already loaded object as never unloaded.
/// Idempotent, no state kept; a no-op when the crate is linked statically into an executable.
pub(crate) fn pin_library() {
    #[cfg(target_os = "linux")]
    // SAFETY: dladdr only reads the address of a function in this object; dlopen with
    // RTLD_NOLOAD returns a handle to an object already loaded, or NULL.
    unsafe {
        let mut info: libc::Dl_info = std::mem::zeroed();
        let here = pin_library as *const libc::c_void;
        if libc::dladdr(here, &mut info) != 0 && !info.dli_fname.is_null() {
            // the handle is deliberately never closed
            let _ = libc::dlopen(info.dli_fname, libc::RTLD_NOW | libc::RTLD_NOLOAD | libc::RTLD_NODELETE);
        }
    }
}
