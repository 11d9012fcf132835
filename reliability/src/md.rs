//! The part of modelDescription.xml an importer needs here: GUID and the variable table.

use std::io::Read;
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

#[derive(Clone, Debug)]
pub struct VarInfo {
    pub name: String,
    pub vr: u32,
    pub causality: String,
    pub variability: String,
    /// The `initial` attribute, when given.
    pub initial: Option<String>,
    pub ty: VarType,
}

impl VarInfo {
    pub fn is_real(&self) -> bool {
        self.ty == VarType::Real
    }
    /// Calculated from the parameters and inputs (read in initialization mode, it is
    /// calculated from the values set so far).
    pub fn is_calculated(&self) -> bool {
        self.initial.as_deref() == Some("calculated")
    }
    pub fn is_integer_access(&self) -> bool {
        self.ty == VarType::Integer
    }
}

#[derive(Clone, Debug)]
pub struct ModelInfo {
    pub guid: String,
    pub model_identifier: String,
    pub vars: Vec<VarInfo>,
}

fn attr(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = tag[start..].find('"')? + start;
    Some(tag[start..end].to_string())
}

impl ModelInfo {
    pub fn from_fmu(path: &Path) -> Result<ModelInfo, String> {
        let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
        let mut zip = zip::ZipArchive::new(file).map_err(|e| e.to_string())?;
        let mut entry = zip
            .by_name("modelDescription.xml")
            .map_err(|e| e.to_string())?;
        let mut xml = String::new();
        entry.read_to_string(&mut xml).map_err(|e| e.to_string())?;
        Self::parse(&xml)
    }

    pub fn parse(xml: &str) -> Result<ModelInfo, String> {
        let root_start = xml
            .find("<fmiModelDescription")
            .ok_or("no fmiModelDescription")?;
        let root_end = xml[root_start..].find('>').ok_or("bad root")? + root_start;
        let guid = attr(&xml[root_start..root_end], "guid").ok_or("no guid")?;
        let model_identifier = xml
            .find("<CoSimulation")
            .and_then(|s| attr(&xml[s..s + xml[s..].find('>')?], "modelIdentifier"))
            .ok_or("no CoSimulation modelIdentifier")?;
        let mut vars = Vec::new();
        let mut rest = xml;
        while let Some(s) = rest.find("<ScalarVariable") {
            let tail = &rest[s..];
            let end = tail.find('>').ok_or("bad ScalarVariable")?;
            let tag = &tail[..end];
            let body = &tail[end..];
            let ty = ["Real", "Integer", "Boolean", "String"]
                .iter()
                .filter_map(|t| body.find(&format!("<{t}")).map(|p| (p, *t)))
                .min()
                .map(|(_, t)| match t {
                    "Real" => VarType::Real,
                    "Integer" => VarType::Integer,
                    "Boolean" => VarType::Boolean,
                    _ => VarType::String,
                })
                .ok_or("variable without type")?;
            vars.push(VarInfo {
                name: attr(tag, "name").ok_or("no name")?,
                vr: attr(tag, "valueReference")
                    .ok_or("no valueReference")?
                    .parse()
                    .map_err(|_| "bad valueReference")?,
                causality: attr(tag, "causality").unwrap_or_else(|| "local".into()),
                variability: attr(tag, "variability").unwrap_or_else(|| "continuous".into()),
                initial: attr(tag, "initial"),
                ty,
            });
            rest = &tail[end..];
        }
        Ok(ModelInfo {
            guid,
            model_identifier,
            vars,
        })
    }

    pub fn var(&self, name: &str) -> &VarInfo {
        self.vars
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.model_identifier))
    }
    pub fn vr(&self, name: &str) -> u32 {
        self.var(name).vr
    }
    /// One past the largest value reference: the first unknown one.
    pub fn unknown_vr(&self) -> u32 {
        self.vars.iter().map(|v| v.vr).max().map_or(0, |m| m + 1)
    }
    /// The value references of every Real variable, in declaration order.
    pub fn real_vrs(&self) -> Vec<u32> {
        self.vars
            .iter()
            .filter(|v| v.is_real())
            .map(|v| v.vr)
            .collect()
    }
    pub fn filter(&self, f: impl Fn(&VarInfo) -> bool) -> Vec<&VarInfo> {
        self.vars.iter().filter(|v| f(v)).collect()
    }
}
