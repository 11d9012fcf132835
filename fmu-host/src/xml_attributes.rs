//! The attributes of an XML element as modelDescription.xml readers of both FMI versions
//! use them: unescaped, looked up by name, with the standard's flags and numbers.

use quick_xml::events::BytesStart;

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
