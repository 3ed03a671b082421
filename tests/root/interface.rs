//! The GPU interfaces, checked on the SPIR-V side: every block the shaders were compiled
//! with has the offsets of the Rust struct it is written from (`dermis::shader_interface`),
//! no module binds two resources at one (set, binding), and every vertex shader's inputs
//! have the formats of `dermis::passes::MESH_ATTRIBUTES` at their locations.
//!
//! A small reader of the SPIR-V words is enough for this (decorations, types and variables);
//! it is written here rather than taken from a crate because it needs a dozen opcodes and no
//! more. Release modules carry no names (the optimizer strips them), so blocks are found by
//! their role: a module's push-constant block is the generated one its source includes, its
//! uniform block at set 0, binding 0 is `frame.glsl`'s.

use std::collections::{BTreeMap, HashMap};

use dermis::gpu::vk;
use dermis::shader_interface as si;

const OP_NAME: u32 = 5;
const OP_ENTRY_POINT: u32 = 15;
const OP_TYPE_INT: u32 = 21;
const OP_TYPE_FLOAT: u32 = 22;
const OP_TYPE_VECTOR: u32 = 23;
const OP_TYPE_ARRAY: u32 = 28;
const OP_TYPE_STRUCT: u32 = 30;
const OP_TYPE_POINTER: u32 = 32;
const OP_VARIABLE: u32 = 59;
const OP_DECORATE: u32 = 71;
const OP_MEMBER_DECORATE: u32 = 72;

const DECORATION_ARRAY_STRIDE: u32 = 6;
const DECORATION_BUILT_IN: u32 = 11;
const DECORATION_LOCATION: u32 = 30;
const DECORATION_BINDING: u32 = 33;
const DECORATION_SET: u32 = 34;
const DECORATION_OFFSET: u32 = 35;

const STORAGE_INPUT: u32 = 1;
const STORAGE_UNIFORM: u32 = 2;
const STORAGE_PUSH_CONSTANT: u32 = 9;
const EXECUTION_VERTEX: u32 = 0;

/// What this test reads of one module.
#[derive(Default)]
struct Module {
    names: HashMap<u32, String>,
    decorations: HashMap<u32, Vec<(u32, u32)>>,
    member_offsets: HashMap<(u32, u32), u32>,
    structs: HashMap<u32, Vec<u32>>,
    arrays: HashMap<u32, u32>,
    /// Scalar and vector types: components.
    components: HashMap<u32, u32>,
    pointers: HashMap<u32, (u32, u32)>,
    /// (result type, id, storage class).
    variables: Vec<(u32, u32, u32)>,
    models: Vec<u32>,
}

fn string(words: &[u32]) -> String {
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).take_while(|b| *b != 0).collect();
    String::from_utf8(bytes).unwrap()
}

fn parse(bytes: &[u8]) -> Module {
    let w: Vec<u32> = bytes.chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect();
    let mut m = Module::default();
    let mut i = 5;
    while i < w.len() {
        let (n, op) = ((w[i] >> 16) as usize, w[i] & 0xffff);
        assert!(n > 0 && i + n <= w.len(), "malformed instruction at word {i}");
        let a = &w[i + 1..i + n];
        match op {
            OP_NAME => {
                m.names.insert(a[0], string(&a[1..]));
            }
            OP_ENTRY_POINT => m.models.push(a[0]),
            OP_TYPE_INT | OP_TYPE_FLOAT => {
                m.components.insert(a[0], 1);
            }
            OP_TYPE_VECTOR => {
                m.components.insert(a[0], a[2]);
            }
            OP_TYPE_ARRAY => {
                m.arrays.insert(a[0], a[1]);
            }
            OP_TYPE_STRUCT => {
                m.structs.insert(a[0], a[1..].to_vec());
            }
            OP_TYPE_POINTER => {
                m.pointers.insert(a[0], (a[1], a[2]));
            }
            OP_VARIABLE => m.variables.push((a[0], a[1], a[2])),
            OP_DECORATE => m.decorations.entry(a[0]).or_default().push((a[1], a.get(2).copied().unwrap_or(0))),
            OP_MEMBER_DECORATE if a[2] == DECORATION_OFFSET => {
                m.member_offsets.insert((a[0], a[1]), a[3]);
            }
            _ => {}
        }
        i += n;
    }
    m
}

impl Module {
    fn decoration(&self, id: u32, d: u32) -> Option<u32> {
        self.decorations.get(&id)?.iter().find(|(k, _)| *k == d).map(|(_, v)| *v)
    }
}

/// One member as `shader_interface` lists it: (name, GLSL type, GLSL array length, offset).
type Member = (&'static str, &'static str, &'static str, usize);

/// Every interface struct: its GLSL type name, its members, and its size.
fn interfaces() -> Vec<(&'static str, Vec<Member>, usize)> {
    use std::mem::size_of;
    vec![
        ("Light", si::GpuLight::members(), size_of::<si::GpuLight>()),
        ("FrameUniforms", si::FrameUniforms::members(), size_of::<si::FrameUniforms>()),
        ("BlurPush", si::BlurPush::members(), size_of::<si::BlurPush>()),
        ("GaussPush", si::GaussPush::members(), size_of::<si::GaussPush>()),
        ("WeightPush", si::WeightPush::members(), size_of::<si::WeightPush>()),
        ("ScreenPush", si::ScreenPush::members(), size_of::<si::ScreenPush>()),
        ("AbsorbancePush", si::AbsorbancePush::members(), size_of::<si::AbsorbancePush>()),
        ("InspectPush", si::InspectPush::members(), size_of::<si::InspectPush>()),
        ("OverlayPush", si::OverlayPush::members(), size_of::<si::OverlayPush>()),
    ]
}

/// The example host's own shaders: their push block is the example's (examples/embed), not
/// dermis's interface.
const HOST_SHADERS: [&str; 2] = ["host_example.vert", "host_example.frag"];

/// The interfaces a shader source was compiled with: the `generated/…` files it includes,
/// directly or through `glsl/*.glsl`, and the blocks each of those declares.
fn included_interfaces(source: &str) -> Vec<&'static str> {
    let glsl = crate::common::root().join("glsl");
    let generated = si::generated_includes();
    let names: Vec<&'static str> = interfaces().into_iter().map(|(n, ..)| n).collect();
    let mut out = vec![];
    let mut todo = vec![source.to_string()];
    let mut seen = vec![];
    while let Some(file) = todo.pop() {
        if seen.contains(&file) {
            continue;
        }
        seen.push(file.clone());
        let text = match generated.iter().find(|(n, _)| *n == file) {
            Some((_, t)) => t.clone(),
            None => std::fs::read_to_string(glsl.join(&file)).unwrap_or_else(|e| panic!("glsl/{file}: {e}")),
        };
        for l in text.lines() {
            if let Some(inc) = l.trim().strip_prefix("#include \"").and_then(|r| r.strip_suffix('"')) {
                todo.push(inc.to_string());
            }
            for &name in &names {
                let declared = l.starts_with(&format!("struct {name} {{")) || l.contains(&format!("uniform {name} {{"));
                if generated.iter().any(|(n, _)| *n == file) && declared && !out.contains(&name) {
                    out.push(name);
                }
            }
        }
    }
    out
}

/// The shader source a module was compiled from (build.rs's variants share their source).
fn source_of(module: &str) -> &str {
    match module {
        "final_screen.frag" => "final.frag",
        "final_invariant.vert" => "final.vert",
        "final_depth_invariant.vert" => "final_depth.vert",
        m => m,
    }
}

/// Compares one SPIR-V struct with the Rust struct `name`: the same members, at the same
/// offsets, arrays at the element's size. The optimizer strips names from release modules,
/// so members are matched by position.
fn compare(
    m: &Module,
    id: u32,
    name: &str,
    module: &str,
    problems: &mut Vec<String>,
    seen: &mut BTreeMap<String, usize>,
) {
    let rust = interfaces();
    let (_, fields, size) = rust.iter().find(|(n, ..)| *n == name).unwrap();
    let members = &m.structs[&id];
    if members.len() != fields.len() {
        problems.push(format!("{module}: {name} has {} members, Rust's struct {}", members.len(), fields.len()));
        return;
    }
    *seen.entry(name.to_string()).or_default() += 1;
    for (i, (&ty, &(field, _, len, offset))) in members.iter().zip(fields).enumerate() {
        match m.member_offsets.get(&(id, i as u32)) {
            Some(&o) if o as usize == offset => {}
            got => problems.push(format!("{module}: {name}.{field} (member {i}) at offset {got:?}, Rust has {offset}")),
        }
        if !len.is_empty() {
            let stride = m.decoration(ty, DECORATION_ARRAY_STRIDE).map(|s| s as usize);
            let element = m.arrays.get(&ty).copied();
            // The arrays of this file hold structs of this file: Light in FrameUniforms.
            let want = rust.iter().find(|(n, ..)| *n == "Light").map(|(_, _, s)| *s);
            if stride != want {
                problems.push(format!("{module}: {name}.{field}: array stride {stride:?}, Rust has {want:?}"));
            }
            if let Some(e) = element.filter(|e| m.structs.contains_key(e)) {
                compare(m, e, "Light", module, problems, seen);
            }
        }
    }
    // The last member ends where Rust's struct does (or, for std140, within its padding).
    let last = members.len() - 1;
    let width = m.components.get(&members[last]).map(|c| 4 * *c as usize);
    if let (Some(&o), Some(w)) = (m.member_offsets.get(&(id, last as u32)), width) {
        if o as usize + w != *size {
            problems.push(format!("{module}: {name} ends at {}, Rust's struct is {size} bytes", o as usize + w));
        }
    }
}

/// The check itself, over (module name, SPIR-V) pairs: every problem, and how many times
/// each interface was compared.
fn check_blocks(modules: &[(&str, &[u8])]) -> (Vec<String>, BTreeMap<String, usize>) {
    let mut problems = vec![];
    let mut seen = BTreeMap::new();
    for (module, bytes) in modules {
        let m = parse(bytes);
        let included = included_interfaces(source_of(module));
        let pointee = |ptr: u32| m.pointers.get(&ptr).map(|p| p.1);
        for &(ptr, id, class) in &m.variables {
            let Some(ty) = pointee(ptr).filter(|t| m.structs.contains_key(t)) else { continue };
            if class == STORAGE_PUSH_CONSTANT {
                let push: Vec<_> = included.iter().filter(|n| n.ends_with("Push")).collect();
                match push[..] {
                    [name] => compare(&m, ty, name, module, &mut problems, &mut seen),
                    [] if HOST_SHADERS.contains(module) => {}
                    _ => problems.push(format!("{module}: a push block, and {push:?} generated push blocks included")),
                }
            } else if class == STORAGE_UNIFORM
                && m.decoration(id, DECORATION_SET) == Some(0)
                && m.decoration(id, DECORATION_BINDING) == Some(0)
            {
                if included.contains(&"FrameUniforms") {
                    compare(&m, ty, "FrameUniforms", module, &mut problems, &mut seen);
                } else {
                    problems.push(format!("{module}: a uniform block at set 0, binding 0 that is not frame.glsl's"));
                }
            }
        }
    }
    (problems, seen)
}

#[test]
fn every_block_has_the_rust_struct_s_offsets() {
    let (problems, seen) = check_blocks(dermis::shaders::ALL);
    assert!(problems.is_empty(), "shader blocks disagree with src/shader_interface.rs:\n{}", problems.join("\n"));
    // Every interface was compared in at least one module.
    for (name, ..) in interfaces() {
        assert!(seen.get(name).copied().unwrap_or(0) > 0, "{name}: compared in no module ({seen:?})");
    }
    assert!(seen["FrameUniforms"] >= 5, "the frame block in only {} modules", seen["FrameUniforms"]);
}

/// The check fails on a module whose block disagrees with Rust: blur.frag with its push
/// block's second member (radius_mm, offset 8) moved to offset 12 in its words.
#[test]
fn a_moved_member_is_caught() {
    let (name, bytes) = dermis::shaders::ALL.iter().find(|(n, _)| *n == "blur.frag").unwrap();
    let m = parse(bytes);
    let &(ptr, ..) = m.variables.iter().find(|v| v.2 == STORAGE_PUSH_CONSTANT).expect("blur.frag's push block");
    let id = m.pointers[&ptr].1;
    let mut w: Vec<u32> = bytes.chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect();
    let mut i = 5;
    let mut patched = false;
    while i < w.len() {
        let (n, op) = ((w[i] >> 16) as usize, w[i] & 0xffff);
        if op == OP_MEMBER_DECORATE && w[i + 1] == id && w[i + 2] == 1 && w[i + 3] == DECORATION_OFFSET {
            assert_eq!(w[i + 4], 8);
            w[i + 4] = 12;
            patched = true;
        }
        i += n;
    }
    assert!(patched, "blur.frag has no offset decoration for its push block's second member");
    assert!(check_blocks(&[(name, bytes)]).0.is_empty(), "the unpatched module passes");
    let bytes: Vec<u8> = w.iter().flat_map(|x| x.to_le_bytes()).collect();
    let (problems, _) = check_blocks(&[(name, &bytes)]);
    assert!(problems.iter().any(|p| p.contains("BlurPush.radius_mm")), "not caught: {problems:?}");
}

#[test]
fn no_module_binds_two_resources_at_one_binding() {
    let mut checked = 0;
    for (name, bytes) in dermis::shaders::ALL {
        let m = parse(bytes);
        let mut at: HashMap<(u32, u32), Vec<String>> = HashMap::new();
        for &(_, id, _) in &m.variables {
            if let (Some(set), Some(binding)) = (m.decoration(id, DECORATION_SET), m.decoration(id, DECORATION_BINDING))
            {
                at.entry((set, binding)).or_default().push(m.names.get(&id).cloned().unwrap_or(format!("%{id}")));
                checked += 1;
            }
        }
        for ((set, binding), vars) in at {
            assert!(vars.len() == 1, "{name}: set {set}, binding {binding} holds {vars:?}");
        }
    }
    assert!(checked > 20, "found only {checked} bound resources");
}

fn components(format: vk::Format) -> u32 {
    match format {
        vk::Format::R32_SFLOAT => 1,
        vk::Format::R32G32_SFLOAT => 2,
        vk::Format::R32G32B32_SFLOAT => 3,
        vk::Format::R32G32B32A32_SFLOAT => 4,
        f => panic!("a vertex format this test does not know: {f:?}"),
    }
}

#[test]
fn vertex_inputs_match_the_mesh_attributes() {
    let mut inputs = 0;
    for (name, bytes) in dermis::shaders::ALL {
        let m = parse(bytes);
        if !m.models.contains(&EXECUTION_VERTEX) {
            continue;
        }
        for &(ptr, id, class) in &m.variables {
            if class != STORAGE_INPUT || m.decoration(id, DECORATION_BUILT_IN).is_some() {
                continue;
            }
            let Some(location) = m.decoration(id, DECORATION_LOCATION) else { continue };
            let ty = m.pointers.get(&ptr).map(|p| p.1).unwrap();
            let got = m.components.get(&ty).copied().unwrap_or(0);
            let attr = dermis::passes::MESH_ATTRIBUTES.iter().find(|a| a.location == location);
            let attr = attr.unwrap_or_else(|| panic!("{name}: input location {location} is no mesh attribute"));
            assert_eq!(got, components(attr.format), "{name}: location {location} reads {got} components");
            inputs += 1;
        }
    }
    assert!(inputs >= 10, "found only {inputs} vertex inputs");
}
