//! `#[derive(KeyDocs)]` for rlnn-core's config structs: each field's doc comment is the doc of
//! its config key, so `rlnn config` prints what rustdoc shows and nothing restates it.
//!
//! The key's doc is the first paragraph of the field's doc comment, its lines joined by single
//! spaces and markdown's backslash escapes dropped; later paragraphs are for rustdoc only. A field whose type is a table of its own adds
//! that table's keys under its name (every field type implements `KeyDocs`; scalars, lists and
//! enums have no keys). The generated impl names `crate::KeyDocs`, so the derive serves
//! rlnn-core alone.

use proc_macro::TokenStream;
use quote::quote;
use syn::{Attribute, Data, DeriveInput, Expr, ExprLit, Fields, Lit, Meta, parse_macro_input};

/// Implements `crate::KeyDocs` for a struct with named fields (its keys) or an enum (none).
#[proc_macro_derive(KeyDocs)]
pub fn derive_key_docs(input: TokenStream) -> TokenStream {
    let input = parse_macro_input!(input as DeriveInput);
    expand(&input)
        .unwrap_or_else(syn::Error::into_compile_error)
        .into()
}

fn expand(input: &DeriveInput) -> syn::Result<proc_macro2::TokenStream> {
    let name = &input.ident;
    let (impl_generics, type_generics, where_clause) = input.generics.split_for_impl();
    let fields = match &input.data {
        Data::Struct(s) => match &s.fields {
            Fields::Named(named) => named.named.iter().collect(),
            _ => {
                return Err(syn::Error::new_spanned(
                    name,
                    "KeyDocs: a config table needs named fields",
                ));
            }
        },
        Data::Enum(_) => Vec::new(),
        Data::Union(_) => {
            return Err(syn::Error::new_spanned(
                name,
                "KeyDocs: unions are no config",
            ));
        }
    };
    let mut pushes = Vec::new();
    for field in fields {
        let key = key_of(field)?;
        let ty = &field.ty;
        if let Some(doc) = key_doc(&field.attrs) {
            pushes.push(quote! { out.push((#key.to_string(), #doc)); });
        }
        pushes.push(quote! {
            out.extend(
                <#ty as crate::KeyDocs>::key_docs()
                    .into_iter()
                    .map(|(k, d)| (format!("{}.{}", #key, k), d)),
            );
        });
    }
    Ok(quote! {
        impl #impl_generics crate::KeyDocs for #name #type_generics #where_clause {
            fn key_docs() -> ::std::vec::Vec<(::std::string::String, &'static str)> {
                #[allow(unused_mut)]
                let mut out = ::std::vec::Vec::new();
                #(#pushes)*
                out
            }
        }
    })
}

/// The field's key: its name, or its serde `rename`; a serde attribute that moves keys
/// elsewhere (`flatten`) is refused rather than documented wrongly.
fn key_of(field: &syn::Field) -> syn::Result<String> {
    let mut key = field
        .ident
        .as_ref()
        .expect("named fields")
        .to_string()
        .trim_start_matches("r#")
        .to_string();
    for attr in field.attrs.iter().filter(|a| a.path().is_ident("serde")) {
        attr.parse_nested_meta(|meta| {
            if meta.path.is_ident("rename") {
                let value: syn::LitStr = meta.value()?.parse()?;
                key = value.value();
            } else if meta.path.is_ident("flatten") {
                return Err(meta.error("KeyDocs: flattened fields are not supported"));
            } else if meta.input.peek(syn::Token![=]) {
                // Other `name = value` settings (skip_serializing_if, with, ...) keep the key.
                let _: Expr = meta.value()?.parse()?;
            }
            Ok(())
        })?;
    }
    Ok(key)
}

/// The first paragraph of the doc comment, its lines trimmed and joined by spaces.
fn key_doc(attrs: &[Attribute]) -> Option<String> {
    let mut lines = Vec::new();
    for attr in attrs.iter().filter(|a| a.path().is_ident("doc")) {
        if let Meta::NameValue(nv) = &attr.meta
            && let Expr::Lit(ExprLit {
                lit: Lit::Str(s), ..
            }) = &nv.value
        {
            let text = s.value();
            let line = text.trim();
            if line.is_empty() {
                if lines.is_empty() {
                    continue;
                }
                break;
            }
            lines.push(line.to_string());
        }
    }
    (!lines.is_empty()).then(|| unescape(&lines.join(" ")))
}

/// Markdown's backslash escapes of punctuation dropped: `\[\[starts\]\]` (written so for
/// rustdoc, which would take `[starts]` for a link) is printed `[[starts]]`.
fn unescape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match chars.peek() {
            Some(&next) if c == '\\' && next.is_ascii_punctuation() => {
                out.push(next);
                chars.next();
            }
            _ => out.push(c),
        }
    }
    out
}
