//! modelDescription.xml as the readers of both FMI versions walk it: each element opened
//! (with its attributes unescaped, looked up by name, with the standard's flags and numbers)
//! or closed, in document order, read with quick-xml.

use quick_xml::Reader;
use quick_xml::events::{BytesStart, Event};

/// One step of the walk.
pub(crate) enum Element<'a> {
    /// A start tag (`empty`: a self-closing one, which is not closed again).
    Open {
        name: &'a str,
        attributes: Attributes,
        empty: bool,
    },
    Close(&'a str),
}

/// Calls `on` for each element of `xml` in document order; refuses a text without an
/// `<fmiModelDescription>`.
pub(crate) fn walk(
    xml: &str,
    mut on: impl FnMut(Element) -> Result<(), String>,
) -> Result<(), String> {
    let mut reader = Reader::from_str(xml);
    let mut seen_root = false;
    loop {
        let event = reader
            .read_event()
            .map_err(|e| format!("modelDescription.xml: {e}"))?;
        match event {
            Event::Start(ref e) | Event::Empty(ref e) => {
                let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                seen_root |= name == "fmiModelDescription";
                on(Element::Open {
                    name: &name,
                    attributes: Attributes::of(e)?,
                    empty: matches!(event, Event::Empty(_)),
                })?
            }
            Event::End(ref e) => on(Element::Close(&String::from_utf8_lossy(e.name().as_ref())))?,
            Event::Eof => break,
            _ => {}
        }
    }
    if seen_root {
        Ok(())
    } else {
        Err("modelDescription.xml has no <fmiModelDescription>".into())
    }
}

/// The attributes of one element, unescaped.
pub(crate) struct Attributes(Vec<(String, String)>);

impl Attributes {
    pub(crate) fn of(e: &BytesStart) -> Result<Self, String> {
        e.attributes()
            .map(|a| {
                let a = a.map_err(|e| e.to_string())?;
                let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
                let value = a.unescape_value().map_err(|e| e.to_string())?.into_owned();
                Ok((key, value))
            })
            .collect::<Result<_, String>>()
            .map(Self)
    }

    pub(crate) fn get(&self, key: &str) -> Option<&str> {
        self.0
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    pub(crate) fn required(&self, element: &str, key: &str) -> Result<&str, String> {
        self.get(key)
            .ok_or_else(|| format!("<{element}> without the attribute {key}"))
    }

    pub(crate) fn flag(&self, key: &str) -> bool {
        self.get(key) == Some("true")
    }

    pub(crate) fn number<T: std::str::FromStr>(&self, key: &str) -> Result<Option<T>, String> {
        self.get(key)
            .map(|v| {
                v.trim()
                    .parse()
                    .map_err(|_| format!("{key}=\"{v}\" is not a number"))
            })
            .transpose()
    }
}
