//! Every WGSL shader of the 3D view parses and validates with naga, and translates to GLSL
//! ES 3.0 (the WebGL2 path), without a GPU. A shader error would otherwise show up only as a
//! blank view on one backend.

use naga::back::glsl;
use naga::valid::{Capabilities, ValidationFlags, Validator};
use sphere_lab::render::shaders;

#[test]
fn every_shader_parses_validates_and_translates_to_webgl2() {
    for (name, source) in shaders::all() {
        let module = naga::front::wgsl::parse_str(&source)
            .unwrap_or_else(|e| panic!("{name} does not parse:\n{}", e.emit_to_string(&source)));
        let info = Validator::new(ValidationFlags::all(), Capabilities::empty())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{name} does not validate: {e:?}"));
        let mut entry_points = 0;
        for entry in &module.entry_points {
            let options = glsl::Options {
                version: glsl::Version::Embedded {
                    version: 300,
                    is_webgl: true,
                },
                ..glsl::Options::default()
            };
            let pipeline = glsl::PipelineOptions {
                shader_stage: entry.stage,
                entry_point: entry.name.clone(),
                multiview: None,
            };
            let mut out = String::new();
            glsl::Writer::new(
                &mut out,
                &module,
                &info,
                &options,
                &pipeline,
                naga::proc::BoundsCheckPolicies::default(),
            )
            .and_then(|mut w| w.write())
            .unwrap_or_else(|e| panic!("{name}:{} has no GLSL ES 3.0 form: {e:?}", entry.name));
            assert!(out.contains("void main()"), "{name}:{}", entry.name);
            entry_points += 1;
        }
        assert!(entry_points >= 2, "{name} has {entry_points} entry points");
    }
}
