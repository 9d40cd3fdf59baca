//! A MinGW import library (`libX.dll.a`) for a DLL under another file name: cargo's own
//! names `flexlink_c.dll`, which the SDK ships as `flexlink.dll`, and an import library
//! records the file name the program will load. Made from the DLL's export table
//! (`object`) by `implib`, so it lists exactly what the DLL exports.

use std::io::Cursor;

use object::Object;

use crate::terminal::{Failure, failed};

/// The GNU-flavour import library of `dll` (its bytes), naming it `dll_name`.
pub fn gnu(dll: &[u8], dll_name: &str) -> Result<Vec<u8>, Failure> {
    let file = object::File::parse(dll)
        .map_err(|e| failed(format!("the Windows C library is not a DLL: {e}")))?;
    let exports = file
        .exports()
        .map_err(|e| failed(format!("the Windows C library's export table: {e}")))?;
    let mut def = format!("LIBRARY {dll_name}\nEXPORTS\n");
    for export in &exports {
        let name = std::str::from_utf8(export.name())
            .map_err(|e| failed(format!("an export of the Windows C library: {e}")))?;
        def.push_str(&format!("    {name}\n"));
    }
    if exports.is_empty() {
        return Err(failed("the Windows C library exports nothing"));
    }
    let library = implib::ImportLibrary::new(&def, implib::MachineType::AMD64, implib::Flavor::Gnu)
        .map_err(|e| failed(format!("the import library of {dll_name}: {e}")))?;
    let mut out = Cursor::new(Vec::new());
    library
        .write_to(&mut out)
        .map_err(|e| failed(format!("the import library of {dll_name}: {e}")))?;
    Ok(out.into_inner())
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_file_that_is_no_dll_is_refused_by_name() {
        let e = super::gnu(b"not a portable executable", "flexlink.dll").unwrap_err();
        assert!(e.message.contains("not a DLL"), "{}", e.message);
    }
}
