//! The header both cores' serialized states begin with (semantics section 7): a tag that says
//! whose state it is and the version of its layout.

use state_codec::{DecodeError, Reader, Writer};

/// Writes the header `tag`, `version`.
pub(crate) fn write(w: &mut Writer, tag: u32, version: u32) {
    w.u32(tag);
    w.u32(version);
}

/// Reads a header written by [`write`] and checks that it is `tag`, `version`; `whose` names
/// the state in the error ("etsmc controller", "plant").
pub(crate) fn read(r: &mut Reader, tag: u32, version: u32, whose: &str) -> Result<(), DecodeError> {
    let found = r.u32()?;
    if found != tag {
        return Err(DecodeError(format!(
            "serialized state is corrupted: tag {found:#010x} is not the {whose} state's {tag:#010x}"
        )));
    }
    let found = r.u32()?;
    if found != version {
        return Err(DecodeError(format!(
            "serialized state has {whose} layout version {found}, this {whose} reads {version}"
        )));
    }
    Ok(())
}
