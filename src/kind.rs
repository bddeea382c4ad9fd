//! The macro that writes a closed kind enum (`[system.<name>]`, `[learner.<name>]`,
//! `[controller.<name>]`, `[exploration.<name>]`) from one line per component, and the
//! `dad list` entry it makes for each. It sits below the components so that a component
//! module can hold its kind's block itself: `system/mod.rs` (where each line also declares
//! the system's module, so a new system is one file plus one line: ARCHITECTURE.md,
//! "Checklists") and `control/explore.rs`; `registry.rs` holds the learners' and
//! controllers' blocks and the `dad list` table.

use serde::Serialize;

/// One kind enum (`[kind.<name>]`) from its list of `Variant(Params) = "name", "about";`
/// lines: the enum (serde, the TOML key picks the variant), `name`, the kind's `dad list`
/// entries in order, and, with `=> Trait, ParamsTrait` after the kind, `validate` (each
/// parameter struct's own), `build` (an `Arc` of the kind's trait) and `params`. Without
/// them (exploration, whose policies are built and checked by hand) only the names and the
/// entries. A line may carry `#[cfg(...)]` (the test-only toy system).
///
/// With `declaring modules` after the parameter trait, each line names its type as
/// `module::Type` and also declares `pub mod module;` (with the line's `#[cfg]`), in the
/// module that invokes the macro. `cargo fmt` does not expand macros, so it does not find
/// those files; `scripts/fmt.sh` formats (and `.ci/run` checks) every file of `src/`.
macro_rules! registry {
    (
        $(#[doc = $doc:literal])*
        $enum:ident: $kind:literal => $trait:ident, $params:path, declaring modules {
            $(
                $(#[doc = $vdoc:literal])*
                $(#[cfg($cfg:meta)])?
                $variant:ident($module:ident :: $ty:ident) = $name:literal, $about:literal;
            )+
        }
    ) => {
        $(
            $(#[cfg($cfg)])?
            pub mod $module;
        )+
        $crate::kind::registry! {
            $(#[doc = $doc])*
            $enum: $kind => $trait, $params {
                $(
                    $(#[doc = $vdoc])*
                    $(#[cfg($cfg)])?
                    $variant($module::$ty) = $name, $about;
                )+
            }
        }
    };
    (
        $(#[doc = $doc:literal])*
        $enum:ident: $kind:literal => $trait:ident, $params:path {
            $(
                $(#[doc = $vdoc:literal])*
                $(#[cfg($cfg:meta)])?
                $variant:ident($ty:ty) = $name:literal, $about:literal;
            )+
        }
    ) => {
        $crate::kind::registry! {
            $(#[doc = $doc])*
            $enum: $kind {
                $(
                    $(#[doc = $vdoc])*
                    $(#[cfg($cfg)])?
                    $variant($ty) = $name, $about;
                )+
            }
        }

        impl $enum {
            /// Checks the parameters.
            ///
            /// # Errors
            /// The first invalid key.
            pub fn validate(&self) -> Result<(), $crate::check::Invalid> {
                match self {
                    $( $(#[cfg($cfg)])? $enum::$variant(c) => c.validate(), )+
                }
            }
            /// Builds the component.
            pub fn build(&self) -> ::std::sync::Arc<dyn $trait> {
                match self {
                    $( $(#[cfg($cfg)])? $enum::$variant(c) => ::std::sync::Arc::new(c.clone()), )+
                }
            }
            /// The parameters, as the kind's parameter trait.
            pub fn params(&self) -> &dyn $params {
                match self {
                    $( $(#[cfg($cfg)])? $enum::$variant(c) => c, )+
                }
            }
        }
    };
    (
        $(#[doc = $doc:literal])*
        $enum:ident: $kind:literal {
            $(
                $(#[doc = $vdoc:literal])*
                $(#[cfg($cfg:meta)])?
                $variant:ident($ty:ty) = $name:literal, $about:literal;
            )+
        }
    ) => {
        $(#[doc = $doc])*
        #[derive(Debug, Clone, ::serde::Serialize, ::serde::Deserialize, PartialEq)]
        pub enum $enum {
            $(
                $(#[doc = $vdoc])*
                $(#[cfg($cfg)])?
                #[serde(rename = $name)]
                $variant($ty),
            )+
        }

        impl $enum {
            /// Registry name (the TOML key).
            pub fn name(&self) -> &'static str {
                match self {
                    $( $(#[cfg($cfg)])? $enum::$variant(_) => $name, )+
                }
            }
            /// The `dad list` entries of this kind, each at its defaults.
            // One `push` per line: a `#[cfg]` can sit on a statement, not on a `vec![]` item.
            #[allow(clippy::vec_init_then_push)]
            pub(crate) fn entries() -> Vec<$crate::kind::Entry> {
                let mut v = Vec::new();
                $(
                    $(#[cfg($cfg)])?
                    v.push($crate::kind::entry($kind, $name, $about, &<$ty>::default()));
                )+
                v
            }
        }
    };
}
pub(crate) use registry;

/// A parameter struct's key table (`| name | default | meaning | valid range |`, Markdown),
/// the file of `src/keys/` that its documentation includes too: `dad list --markdown`
/// prints it with the code's defaults (docs/configuration.md).
pub trait Keys {
    /// The table's text.
    const KEYS: &'static str;
}

/// `impl Keys for TYPE` with the table of `src/keys/<FILE>` (a path relative to the calling
/// file, as `include_str!` takes it).
macro_rules! keys {
    ($ty:ty, $file:literal) => {
        impl $crate::kind::Keys for $ty {
            const KEYS: &'static str = include_str!($file);
        }
    };
}
pub(crate) use keys;

/// One `dad list` entry: kind, name, one-line description, and its default parameters as TOML.
pub struct Entry {
    /// `system`, `learner`, `controller` or `exploration`.
    pub kind: &'static str,
    /// Registry name.
    pub name: &'static str,
    /// What it is.
    pub about: &'static str,
    /// `[kind.name]` with every parameter at its default.
    pub defaults: String,
    /// Its key table ([`Keys`]).
    pub keys: &'static str,
}

/// The entry of the component `name` of `kind` whose default parameters are `value`.
pub(crate) fn entry<T: Serialize + Keys>(
    kind: &'static str,
    name: &'static str,
    about: &'static str,
    value: &T,
) -> Entry {
    let mut outer = toml::Table::new();
    let mut inner = toml::Table::new();
    if let Ok(toml::Value::Table(t)) = toml::Value::try_from(value) {
        inner.insert(name.to_string(), toml::Value::Table(t));
    }
    outer.insert(kind.to_string(), toml::Value::Table(inner));
    Entry {
        kind,
        name,
        about,
        defaults: toml::to_string(&outer).unwrap_or_default(),
        keys: T::KEYS,
    }
}
