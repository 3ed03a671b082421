//! The validation gate can fail, and shutdown leaks nothing.

use crate::common;

use dermis::gpu::{self, vk, Access, Image, ImageKind, Transition};
use dermis::scene::{Light, Scene};
use dermis::{FrameOptions, Renderer};
use glam::Vec3;

/// Two clears write one image; `with_barrier` decides whether a barrier separates them.
fn two_writes(ctx: &dermis::Context, with_barrier: bool) {
    let img = Image::new(ctx, "gate.target", ImageKind::ColorTarget, vk::Format::R8G8B8A8_UNORM, 64, 64).unwrap();
    ctx.one_shot(|cmd| {
        cmd.barriers(&[Transition { image: &img, from: Access::Undefined, to: Access::TransferDst }]);
        cmd.clear_color(&img, [1.0, 0.0, 0.0, 1.0]);
        if with_barrier {
            cmd.barriers(&[Transition { image: &img, from: Access::TransferDst, to: Access::TransferDst }]);
        }
        cmd.clear_color(&img, [0.0, 1.0, 0.0, 1.0]);
        Ok(())
    })
    .unwrap();
}

#[test]
fn gate_reports_a_missing_barrier() {
    let ctx = common::ctx();
    two_writes(&ctx, false);
    let msgs = ctx.validation_log().take();
    assert!(
        msgs.iter().any(|m| m.contains("SYNC-HAZARD-WRITE-AFTER-WRITE")),
        "the hazard was not reported; got: {msgs:?}"
    );
}

#[test]
fn gate_is_clean_with_the_barrier() {
    let ctx = common::ctx();
    two_writes(&ctx, true);
    common::assert_clean(&ctx);
}

#[test]
fn gate_reports_a_missing_layout_transition() {
    let ctx = common::ctx();
    let img =
        Image::new(&ctx, "gate.untransitioned", ImageKind::ColorTarget, vk::Format::R8G8B8A8_UNORM, 16, 16).unwrap();
    ctx.one_shot(|cmd| {
        // Clearing an image still in UNDEFINED layout as if it were TRANSFER_DST_OPTIMAL.
        cmd.clear_color(&img, [0.0; 4]);
        Ok(())
    })
    .unwrap();
    let msgs = ctx.validation_log().take();
    assert!(!msgs.is_empty(), "rendering to an UNDEFINED-layout image went unreported");
}

#[test]
fn shutdown_leaks_nothing() {
    let ctx = common::ctx();
    let log = ctx.validation_log();
    let head = dermis::scene::builtin::build(1);
    let mut scene =
        Scene::with_mesh(head.mesh, 45.0, vec![Light::directional(Vec3::new(0.3, 0.5, 1.0), Vec3::ONE, true)]);
    scene.quality.light_map = 128;
    scene.quality.shadow_map = 128;
    scene.output = [64, 64];
    {
        let mut r = Renderer::new(&ctx, &scene).unwrap();
        r.render(&scene, &FrameOptions::default()).unwrap();
        let _ =
            gpu::read_image(&ctx, &Image::new(&ctx, "tmp", ImageKind::Texture, vk::Format::R8_UNORM, 4, 4).unwrap());
        assert!(!ctx.live_allocations().is_empty(), "the renderer should hold allocations");
    }
    assert_eq!(ctx.live_allocations(), Vec::<String>::new(), "allocations outlived their owners");
    assert_eq!(ctx.allocated_bytes(), Some(0), "gpu-allocator still reports allocated bytes");
    common::assert_clean(&ctx);
    drop(ctx);
    // The object tracker reports leaked Vulkan objects at vkDestroyDevice/vkDestroyInstance;
    // dermis reports leaked allocations into the same log.
    let after = log.take();
    assert!(after.is_empty(), "leaks reported at shutdown:\n{}", after.join("\n"));
}
