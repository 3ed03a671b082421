//! Reading a scene file's TOML into a [`SceneFile`], collecting every problem on the way
//! (unknown keys, with a hint when a key sits in another table; wrong types; missing keys)
//! and then every problem of [`SceneFile::validate`], each placed at its line and column.

use std::ops::Range;

use toml_edit::{ImDocument, Item, TableLike, Value};

use crate::scene::format::file::{
    CameraFile, LightFile, MapSource, MaterialFile, OutputFile, Region, SceneFile, TranslucentFile, ValueOrRgb,
};
use crate::scene::format::keys::{self, Table};
use crate::scene::format::validate::Problem;
use crate::scene::uv::atlas::UvMode;
use crate::scene::{Diffusion, DilateMode, KernelKind, LightMapFilter, Quality};

/// The file's values (defaults where a key is left out or wrong) and every problem, in file
/// order; or the TOML syntax error (one: the parser stops there).
pub(in crate::scene) fn read(text: &str) -> Result<(SceneFile, Vec<Problem>), toml_edit::TomlError> {
    let doc = ImDocument::parse(text)?;
    let mut r = Reader { problems: vec![], spans: vec![] };
    let root = Tab { t: doc.as_table(), table: Some(Table::Top), allowed: &[], path: String::new(), span: None };
    let mut f = SceneFile::default();
    match r.text(&root, "mesh") {
        Some(m) => f.mesh = m,
        None if root.t.contains_key("mesh") => {}
        None => r.missing(&root, "mesh", "\"builtin\" or an OBJ path"),
    }
    f.mm_per_unit = r.opt_num(&root, "mm_per_unit");
    r.num(&root, "scale", &mut f.scale);
    r.choice(&root, "uv", &UvMode::NAMES, &mut f.uv);
    f.preset = r.text(&root, "preset");
    if let Some(t) = r.table(&root, Table::Material) {
        r.material(&t, &mut f.material);
    }
    if let Some(t) = r.table(&root, Table::Quality) {
        r.quality(&t, &mut f.quality);
    }
    if let Some(t) = r.table(&root, Table::Output) {
        r.output(&t, &mut f.output);
    }
    if let Some(t) = r.table(&root, Table::Camera) {
        r.camera(&t, &mut f.camera);
    }
    for t in r.list(&root, Table::Light) {
        f.lights.push(r.light(&t));
    }
    for t in r.list(&root, Table::Translucent) {
        f.translucent.push(r.translucent(&t));
    }
    r.finish(&root);

    // The value checks, on what was read, except where reading already found a problem
    // with the key (a missing `kind` is not also an unknown kind).
    let read_problems: Vec<String> = r.problems.iter().map(|(_, p)| p.key.clone()).collect();
    for p in f.validate() {
        let covered = read_problems.iter().any(|k| p.key == *k || p.key.starts_with(&format!("{k}.")));
        if !covered {
            let span = r.span_of(&p.key);
            r.problems.push((span, p));
        }
    }
    let mut problems = r.problems;
    problems.sort_by_key(|(span, _)| span.as_ref().map(|s| s.start));
    let problems = problems
        .into_iter()
        .map(|(span, mut p)| {
            p.at = span.map(|s| line_col(text, s.start));
            p
        })
        .collect();
    Ok((f, problems))
}

/// 1-based line and column (in characters) of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// A table being read.
struct Tab<'a> {
    t: &'a dyn TableLike,
    /// The format's table, or `None` for a nested inline table (a map, a region) whose
    /// keys are `allowed`.
    table: Option<Table>,
    allowed: &'static [&'static str],
    /// Its path in messages: `""`, `quality`, `light[1]`, `material.exponent`.
    path: String,
    span: Option<Range<usize>>,
}

impl Tab<'_> {
    fn knows(&self, key: &str) -> bool {
        match self.table {
            Some(t) => keys::is_key(t, key),
            None => self.allowed.contains(&key),
        }
    }

    fn key_path(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    fn place(&self) -> String {
        match self.table {
            Some(t) => t.place(),
            None => format!("in {}", self.path),
        }
    }
}

struct Reader {
    problems: Vec<(Option<Range<usize>>, Problem)>,
    /// Every key and table read, with where it is: to place the problems the value
    /// checks find.
    spans: Vec<(String, Range<usize>)>,
}

/// A value as the messages quote it (short).
fn shown(item: &Item) -> String {
    match item {
        Item::Value(v) => {
            let s = v.to_string();
            let s = s.trim();
            if s.chars().count() > 40 {
                format!("{}...", s.chars().take(37).collect::<String>())
            } else {
                s.to_string()
            }
        }
        Item::Table(_) => "a table".into(),
        Item::ArrayOfTables(_) => "a list of tables".into(),
        Item::None => "nothing".into(),
    }
}

fn number(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) => Some(*x.value()),
        Value::Integer(i) => Some(*i.value() as f64),
        _ => None,
    }
}

fn floats<const N: usize>(v: &Value) -> Option<[f32; N]> {
    let a = v.as_array()?;
    if a.len() != N {
        return None;
    }
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(a.iter()) {
        *o = number(x)? as f32;
    }
    Some(out)
}

impl Reader {
    fn push(&mut self, span: Option<Range<usize>>, key: String, message: String) {
        self.problems.push((span, Problem::new(key, message)));
    }

    fn span_of(&self, key: &str) -> Option<Range<usize>> {
        let mut k = key;
        loop {
            if let Some((_, s)) = self.spans.iter().find(|(p, _)| p == k) {
                return Some(s.clone());
            }
            k = &k[..k.rfind(['.', '['])?];
        }
    }

    /// The item of `key`, if present, with its path; records where it is.
    fn get<'a>(&mut self, tab: &Tab<'a>, key: &'static str) -> Option<(&'a Item, String)> {
        assert!(tab.knows(key), "the reader reads `{key}` {}, which the key list lacks", tab.place());
        let (k, item) = tab.t.get_key_value(key)?;
        let path = tab.key_path(key);
        if let Some(span) = item.span().or_else(|| k.span()) {
            self.spans.push((path.clone(), span));
        }
        Some((item, path))
    }

    fn wrong(&mut self, item: &Item, path: &str, expected: &str) {
        let span = item.span().or_else(|| self.span_of(path));
        self.push(span, path.into(), format!("{path} = {}: expected {expected}", shown(item)));
    }

    fn missing(&mut self, tab: &Tab, key: &str, what: &str) {
        let path = tab.key_path(key);
        let of = if tab.path.is_empty() { String::new() } else { format!("{}: ", tab.path) };
        self.push(tab.span.clone(), path, format!("{of}missing `{key}` ({what})"));
    }

    fn num(&mut self, tab: &Tab, key: &'static str, out: &mut f32) {
        if let Some(v) = self.opt_num(tab, key) {
            *out = v;
        }
    }

    fn opt_num(&mut self, tab: &Tab, key: &'static str) -> Option<f32> {
        let (item, path) = self.get(tab, key)?;
        match item.as_value().and_then(number) {
            Some(v) => Some(v as f32),
            None => {
                self.wrong(item, &path, "a number");
                None
            }
        }
    }

    fn whole(&mut self, tab: &Tab, key: &'static str, max: u64) -> Option<u64> {
        let (item, path) = self.get(tab, key)?;
        match item.as_value().and_then(Value::as_integer) {
            Some(i) if i >= 0 && i as u64 <= max => Some(i as u64),
            _ => {
                let range = if max == u64::MAX { ">= 0".to_string() } else { format!("from 0 to {max}") };
                self.wrong(item, &path, &format!("a whole number {range}"));
                None
            }
        }
    }

    fn u32(&mut self, tab: &Tab, key: &'static str, out: &mut u32) {
        if let Some(v) = self.whole(tab, key, u32::MAX as u64) {
            *out = v as u32;
        }
    }

    fn flag(&mut self, tab: &Tab, key: &'static str, out: &mut bool) {
        if let Some((item, path)) = self.get(tab, key) {
            match item.as_value().and_then(Value::as_bool) {
                Some(b) => *out = b,
                None => self.wrong(item, &path, "true or false"),
            }
        }
    }

    fn text(&mut self, tab: &Tab, key: &'static str) -> Option<String> {
        let (item, path) = self.get(tab, key)?;
        match item.as_str() {
            Some(s) => Some(s.to_string()),
            None => {
                self.wrong(item, &path, "a string");
                None
            }
        }
    }

    fn floats<const N: usize>(&mut self, tab: &Tab, key: &'static str) -> Option<[f32; N]> {
        let (item, path) = self.get(tab, key)?;
        match item.as_value().and_then(floats::<N>) {
            Some(v) => Some(v),
            None => {
                let like = ["1.0", "0.5", "0.25"][..N.min(3)].join(", ");
                self.wrong(item, &path, &format!("{N} numbers, like [{like}]"));
                None
            }
        }
    }

    fn choice<T: Copy>(&mut self, tab: &Tab, key: &'static str, names: &[(&str, T)], out: &mut T) {
        let Some((item, path)) = self.get(tab, key) else { return };
        match item.as_str().and_then(|s| names.iter().find(|(n, _)| *n == s)) {
            Some((_, v)) => *out = *v,
            None => {
                let allowed = names.iter().map(|(n, _)| format!("\"{n}\"")).collect::<Vec<_>>().join(", ");
                self.wrong(item, &path, &format!("one of {allowed}"));
            }
        }
    }

    /// A nested table: `[material]`, or `{ ... }` in place of a value.
    fn sub<'a>(
        &mut self,
        item: &'a Item,
        path: String,
        table: Option<Table>,
        allowed: &'static [&'static str],
    ) -> Option<Tab<'a>> {
        let t = item.as_table_like()?;
        let span = item.span();
        if let Some(s) = &span {
            self.spans.push((path.clone(), s.clone()));
        }
        Some(Tab { t, table, allowed, path, span })
    }

    /// One of the format's single tables, as `[name]` or `name = { ... }`.
    fn table<'a>(&mut self, root: &Tab<'a>, table: Table) -> Option<Tab<'a>> {
        let (item, path) = self.get(root, table.name())?;
        if let Item::ArrayOfTables(a) = item {
            let span = a.iter().next().and_then(|t| t.span());
            self.push(span, path, format!("there is one {0}: write {0}, not [{0}]", table.header()));
            return None;
        }
        let tab = self.sub(item, path.clone(), Some(table), &[]);
        if tab.is_none() {
            self.wrong(item, &path, &format!("a table, {}", table.header()));
        }
        tab
    }

    /// One of the format's lists of tables: `[[name]]` each, or `name = [{ ... }, ...]`.
    fn list<'a>(&mut self, root: &Tab<'a>, table: Table) -> Vec<Tab<'a>> {
        let Some((item, path)) = self.get(root, table.name()) else { return vec![] };
        let mut out = vec![];
        match item {
            Item::ArrayOfTables(a) => {
                for (i, t) in a.iter().enumerate() {
                    let p = format!("{path}[{i}]");
                    if let Some(s) = t.span() {
                        self.spans.push((p.clone(), s));
                    }
                    out.push(Tab { t, table: Some(table), allowed: &[], path: p, span: t.span() });
                }
            }
            Item::Value(Value::Array(a)) => {
                for (i, v) in a.iter().enumerate() {
                    let p = format!("{path}[{i}]");
                    match v.as_inline_table() {
                        Some(t) => {
                            if let Some(s) = v.span() {
                                self.spans.push((p.clone(), s));
                            }
                            out.push(Tab { t, table: Some(table), allowed: &[], path: p, span: v.span() });
                        }
                        None => self.wrong(&Item::Value(v.clone()), &p, "a table { ... }"),
                    }
                }
            }
            Item::Table(t) => {
                // `[light]` for `[[light]]`: say so, and read it anyway for its own problems.
                self.push(
                    t.span(),
                    path.clone(),
                    format!(
                        "{} is a list: write {} for each entry",
                        format_args!("[{}]", table.name()),
                        table.header()
                    ),
                );
                let p = format!("{path}[0]");
                out.push(Tab { t, table: Some(table), allowed: &[], path: p, span: t.span() });
            }
            other => self.wrong(other, &path, &format!("a list of tables, {}", table.header())),
        }
        out
    }

    /// Every key of `tab` that is not a key of its table, with a hint where one helps.
    fn finish(&mut self, tab: &Tab) {
        for (k, item) in tab.t.iter() {
            if tab.knows(k) {
                continue;
            }
            let span = tab.t.key(k).and_then(|key| key.span()).or_else(|| item.span());
            let path = tab.key_path(k);
            let place = tab.place();
            let hint = match tab.table {
                None => format!(" (allowed: {})", tab.allowed.join(", ")),
                Some(table) => {
                    let elsewhere = keys::tables_with(k, table);
                    if !elsewhere.is_empty() {
                        let places: Vec<String> = elsewhere.iter().map(|t| t.place()).collect();
                        format!(": `{k}` belongs {}", places.join(" or "))
                    } else if let Some(t) = Table::named(k) {
                        format!(": {} is a table of its own, at the top level", t.header())
                    } else if let Some(near) = keys::near_miss(k, table) {
                        format!("; did you mean `{near}`?")
                    } else {
                        format!(" (allowed: {})", keys::names(table))
                    }
                }
            };
            self.push(span, path, format!("unknown key `{k}` {place}{hint}"));
        }
    }

    fn material(&mut self, t: &Tab, m: &mut MaterialFile) {
        m.albedo = self.map(t, "albedo");
        m.normal = self.map(t, "normal");
        m.specular = self.map(t, "specular");
        m.exponent = self.map(t, "exponent");
        m.kernel_size = self.map(t, "kernel_size");
        self.num(t, "max_radius_mm", &mut m.max_radius_mm);
        if let Some(v) = self.floats::<2>(t, "exponent_range") {
            m.exponent_range = v;
        }
        self.num(t, "specular_scale", &mut m.specular_scale);
        self.num(t, "rim", &mut m.rim);
        self.num(t, "f0", &mut m.f0);
        self.u32(t, "bake_size", &mut m.bake_size);
        self.num(t, "transmittance", &mut m.transmittance);
        self.finish(t);
    }

    /// A map: a name, or `{ value, regions }`.
    fn map(&mut self, t: &Tab, key: &'static str) -> Option<MapSource> {
        let (item, path) = self.get(t, key)?;
        if let Some(s) = item.as_str() {
            // `"builtin"` is what a left-out map means.
            return (s != "builtin").then(|| MapSource::Named(s.to_string()));
        }
        let Some(vt) = self.sub(item, path.clone(), None, &["value", "regions"]) else {
            self.wrong(item, &path, "\"builtin\", an image path, or { value = v, regions = [...] }");
            return None;
        };
        let value = match self.get(&vt, "value") {
            Some((item, p)) => match item.as_value() {
                Some(v) if number(v).is_some() => number(v).map(|x| ValueOrRgb::Scalar(x as f32)),
                Some(v) if floats::<3>(v).is_some() => floats::<3>(v).map(ValueOrRgb::Rgb),
                _ => {
                    self.wrong(item, &p, "a number or [r, g, b]");
                    None
                }
            },
            None => {
                self.missing(&vt, "value", "a number or [r, g, b]");
                None
            }
        };
        let mut regions = vec![];
        if let Some((item, p)) = self.get(&vt, "regions") {
            match item.as_array() {
                Some(a) => {
                    for (i, v) in a.iter().enumerate() {
                        let rp = format!("{p}[{i}]");
                        let Some(rt) = v.as_inline_table() else {
                            self.wrong(&Item::Value(v.clone()), &rp, "{ center = [x, y, z], radius = r, value = v }");
                            continue;
                        };
                        let tab = Tab {
                            t: rt,
                            table: None,
                            allowed: &["center", "radius", "value"],
                            path: rp,
                            span: v.span(),
                        };
                        let center = self.floats::<3>(&tab, "center");
                        let radius = self.opt_num(&tab, "radius");
                        let value = self.opt_num(&tab, "value");
                        for (k, present) in
                            [("center", center.is_some()), ("radius", radius.is_some()), ("value", value.is_some())]
                        {
                            if !present && !rt.contains_key(k) {
                                self.missing(&tab, k, "every region has center, radius and value");
                            }
                        }
                        self.finish(&tab);
                        if let (Some(center), Some(radius), Some(value)) = (center, radius, value) {
                            regions.push(Region { center, radius, value });
                        }
                    }
                }
                None => self.wrong(item, &p, "a list of { center, radius, value }"),
            }
        }
        self.finish(&vt);
        value.map(|value| MapSource::Value { value, regions })
    }

    fn quality(&mut self, t: &Tab, q: &mut Quality) {
        self.u32(t, "light_map", &mut q.light_map);
        self.u32(t, "shadow_map", &mut q.shadow_map);
        self.u32(t, "blur_taps", &mut q.blur_taps);
        self.u32(t, "blur_passes", &mut q.blur_passes);
        self.choice(t, "kernel", &KernelKind::NAMES, &mut q.kernel);
        self.choice(t, "dilate", &DilateMode::NAMES, &mut q.dilate);
        self.num(t, "pcf_radius", &mut q.pcf_radius);
        self.num(t, "shadow_normal_offset", &mut q.shadow_normal_offset);
        self.num(t, "shadow_footprint", &mut q.shadow_footprint);
        self.flag(t, "receiver_plane", &mut q.receiver_plane);
        self.choice(t, "light_map_filter", &LightMapFilter::NAMES, &mut q.light_map_filter);
        self.u32(t, "pcf_grid", &mut q.pcf_grid);
        self.flag(t, "culling", &mut q.culling);
        self.num(t, "cull_margin", &mut q.cull_margin);
        if let Some(s) = self.whole(t, "seed", u64::MAX) {
            q.seed = s;
        }
        self.flag(t, "fp32_light_map", &mut q.fp32_light_map);
        self.choice(t, "diffusion", &Diffusion::NAMES, &mut q.diffusion);
        self.u32(t, "screen_taps", &mut q.screen_taps);
        self.flag(t, "screen_follow_surface", &mut q.screen_follow_surface);
        self.finish(t);
    }

    fn output(&mut self, t: &Tab, o: &mut OutputFile) {
        self.u32(t, "width", &mut o.width);
        self.u32(t, "height", &mut o.height);
        self.num(t, "exposure", &mut o.exposure);
        self.finish(t);
    }

    fn camera(&mut self, t: &Tab, c: &mut CameraFile) {
        c.position = self.floats::<3>(t, "position");
        c.target = self.floats::<3>(t, "target");
        self.num(t, "fov_deg", &mut c.fov_deg);
        c.near = self.opt_num(t, "near");
        c.far = self.opt_num(t, "far");
        self.finish(t);
    }

    fn light(&mut self, t: &Tab) -> LightFile {
        let mut l = LightFile::default();
        match self.text(t, "kind") {
            Some(k) => l.kind = k,
            None if t.t.contains_key("kind") => {}
            None => self.missing(t, "kind", "\"directional\" or \"spot\""),
        }
        l.direction = self.floats::<3>(t, "direction");
        l.position = self.floats::<3>(t, "position");
        l.target = self.floats::<3>(t, "target");
        self.num(t, "angle_deg", &mut l.angle_deg);
        if let Some(c) = self.floats::<3>(t, "color") {
            l.color = c;
        }
        self.num(t, "intensity", &mut l.intensity);
        self.flag(t, "shadows", &mut l.shadows);
        self.finish(t);
        l
    }

    fn translucent(&mut self, t: &Tab) -> TranslucentFile {
        let mut c = TranslucentFile { mesh: self.text(t, "mesh"), ..TranslucentFile::default() };
        if let Some(v) = self.floats::<3>(t, "center") {
            c.center = v;
        }
        if let Some(v) = self.floats::<3>(t, "normal") {
            c.normal = v;
        }
        if let Some(v) = self.floats::<2>(t, "size") {
            c.size = v;
        }
        match self.floats::<3>(t, "color") {
            Some(v) => c.color = v,
            None if t.t.contains_key("color") => {}
            None => self.missing(t, "color", "the linear colour it lets through, [r, g, b]"),
        }
        match self.opt_num(t, "opacity") {
            Some(v) => c.opacity = v,
            None if t.t.contains_key("opacity") => {}
            None => self.missing(t, "opacity", "0..=1"),
        }
        self.finish(t);
        c
    }
}
