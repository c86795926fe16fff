//! Invalid requests are refused with errors, not panics.

mod render_support;

use quadplan::render::{OffscreenTarget, RenderError, RenderedImage, Renderer};
use render_support::*;

#[test]
fn zero_and_oversized_images_are_refused() {
    let Some(context) = context() else {
        return;
    };
    let device = context.device();
    let max = device.limits().max_texture_dimension_2d;
    for (w, h) in [(0, 240), (320, 0), (0, 0), (max + 1, 16), (16, max + 1)] {
        match OffscreenTarget::new(device, w, h, 1) {
            Err(RenderError::InvalidSize {
                width,
                height,
                max: m,
            }) => {
                assert_eq!((width, height, m), (w, h, max));
                let message = RenderError::InvalidSize {
                    width,
                    height,
                    max: m,
                }
                .to_string();
                assert!(message.contains(&max.to_string()), "{message}");
            }
            other => panic!("{w}x{h} was not refused: {other:?}"),
        }
    }
    assert!(OffscreenTarget::new(device, 1, 1, 1).is_ok());
}

#[test]
fn unsupported_sample_counts_are_refused() {
    let Some(context) = context() else {
        return;
    };
    for samples in [0, 2, 3, 8, 16] {
        assert!(matches!(
            Renderer::new(context.device(), OffscreenTarget::FORMAT, samples),
            Err(RenderError::InvalidSampleCount(s)) if s == samples
        ));
    }
}

#[test]
fn resizing_to_zero_is_an_error() {
    let Some(mut offscreen) = offscreen(64, 48) else {
        return;
    };
    assert!(matches!(
        offscreen.resize(0, 10),
        Err(RenderError::InvalidSize { .. })
    ));
    // Still usable afterwards.
    let scene = small_scene();
    let camera = camera_for(&scene);
    assert!(offscreen.render(&scene, &camera).is_ok());
}

#[test]
fn png_is_written_atomically_and_missing_folders_are_io_errors() {
    let image = RenderedImage::from_rgba(2, 1, vec![255, 0, 0, 255, 0, 255, 0, 255]);
    let Some(image) = image else {
        panic!("2x1 image rejected");
    };
    let dir = std::env::temp_dir().join(format!("quadplan-render-png-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_default();
    let path = dir.join("tiny.png");
    assert!(image.write_png(&path).is_ok());
    let decoded = image::open(&path).map(|i| i.to_rgba8());
    assert!(decoded.is_ok_and(|i| i.as_raw() == image.as_rgba()));
    // No temporary file is left behind.
    let leftovers = std::fs::read_dir(&dir).map(|d| d.count()).unwrap_or(0);
    assert_eq!(leftovers, 1);
    let missing = dir.join("no/such/folder/x.png");
    assert!(matches!(
        image.write_png(&missing),
        Err(RenderError::Io { .. })
    ));
    let _ = std::fs::remove_dir_all(&dir);
    assert!(RenderedImage::from_rgba(2, 2, vec![0; 3]).is_none());
}
