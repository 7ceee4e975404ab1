# Renders the rig (a chrome ball on a post beside the printed tag, on a table, under an HDRI)
# with Blender Cycles: an independent renderer for `calibrate sphere` and the probe.
#
#   blender -b --factory-startup -P render_rig.py -- --rig rig.json --marker-svg marker.svg \
#       --marker-png marker_300dpi.png --hdri city.exr --out DIR [--width 640 --height 480
#       --focal-px 620 --samples 64 --views 8 --jpeg-quality 85 --threads 2]
#
# Writes DIR/png/view_N.png (8-bit sRGB, Standard view transform: codes follow the sRGB curve),
# DIR/jpeg/view_N.jpg (with --jpeg-quality > 0), DIR/camera.cameramodel (LENSMODEL_PINHOLE),
# DIR/truth/poses.json (T_cm, marker to camera, docs/conventions.md) and DIR/truth/scene.json
# (the ball's centre and radius read back from the Blender scene, the render time per frame).
# Blender's world is the marker frame M: +z up out of the table, the tag centred at the origin.
import argparse
import json
import math
import os
import re
import sys
import time

import bpy
from mathutils import Matrix, Vector


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="render_rig.py")
    p.add_argument("--rig", required=True, help="rig.json: the true marker and sphere")
    p.add_argument("--marker-svg", required=True, help="marker.svg from `probetool targets`")
    p.add_argument("--marker-png", required=True, help="its marker_<dpi>dpi.png")
    p.add_argument("--hdri", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    p.add_argument("--focal-px", type=float, default=620.0)
    p.add_argument("--samples", type=int, default=64)
    p.add_argument("--views", type=int, default=8)
    p.add_argument("--distance-m", type=float, default=0.5)
    p.add_argument("--exposure", type=float, default=0.0, help="Cycles film exposure, stops")
    p.add_argument("--post-radius-m", type=float, default=0.004, help="0: the ball floats")
    p.add_argument("--reflectance", type=float, default=0.63, help="chrome at normal incidence")
    p.add_argument("--mirror", choices=["principled", "glossy"], default="principled",
                   help="principled: metallic, reflectance rising to 1 at grazing (chrome); "
                        "glossy: constant reflectance (as the studio's fresnel 0)")
    p.add_argument("--filter-px", type=float, default=1.5, help="Cycles pixel filter width")
    p.add_argument("--jpeg-quality", type=int, default=85, help="0: PNG only")
    p.add_argument("--threads", type=int, default=2)
    return p.parse_args(argv)


def fail(msg):
    print("render_rig.py: " + msg, file=sys.stderr)
    sys.exit(2)


def tag_square_mm(svg_path):
    """The tag's black square in the SVG's millimetres (x0, y0, x1, y1) and the page size.

    The tag is drawn as black cells (<rect ... fill="black"/>); the square is their bounding box.
    """
    text = open(svg_path).read()
    page = re.search(r'viewBox="0 0 ([0-9.]+) ([0-9.]+)"', text)
    if not page:
        fail(f"{svg_path}: no viewBox")
    cells = [tuple(float(v) for v in m.groups()) for m in re.finditer(
        r'<rect x="([0-9.]+)" y="([0-9.]+)" width="([0-9.]+)" height="([0-9.]+)" fill="black"', text)]
    if not cells:
        fail(f"{svg_path}: no black cells of a tag")
    x0 = min(c[0] for c in cells)
    y0 = min(c[1] for c in cells)
    x1 = max(c[0] + c[2] for c in cells)
    y1 = max(c[1] + c[3] for c in cells)
    return (x0, y0, x1, y1), (float(page.group(1)), float(page.group(2)))


def make_plane(name, x0, y0, x1, y1, z, uv=True):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([(x0, y0, z), (x1, y0, z), (x1, y1, z), (x0, y1, z)], [], [(0, 1, 2, 3)])
    if uv:
        layer = mesh.uv_layers.new()
        for loop, st in zip(layer.data, [(0, 0), (1, 0), (1, 1), (0, 1)]):
            loop.uv = st
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.collection.objects.link(obj)
    return obj


def diffuse_material(name, rgb):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*rgb, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.8
    bsdf.inputs["Specular"].default_value = 0.2
    return mat


def ramped_material(name, roughness, specular, make_source, dark, light):
    """A matte material whose albedo runs from dark to light along a texture's value."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    bsdf = nt.nodes["Principled BSDF"]
    bsdf.inputs["Roughness"].default_value = roughness
    bsdf.inputs["Specular"].default_value = specular
    ramp = nt.nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.elements[0].color = (*dark, 1)
    ramp.color_ramp.elements[1].color = (*light, 1)
    nt.links.new(make_source(nt), ramp.inputs["Fac"])
    nt.links.new(ramp.outputs["Color"], bsdf.inputs["Base Color"])
    return mat


def paper_material(png_path):
    """The printed marker: white paper 0.8, ink 0.03 (linear albedo), matte."""
    def page(nt):
        tex = nt.nodes.new("ShaderNodeTexImage")
        tex.image = bpy.data.images.load(png_path)
        tex.image.colorspace_settings.name = "sRGB"
        tex.interpolation = "Linear"
        return tex.outputs["Color"]
    return ramped_material("paper", 0.9, 0.1, page, (0.03, 0.03, 0.03), (0.8, 0.8, 0.8))


def table_material():
    """A wooden-looking table: brown albedo with a noise texture (edges a rim search can meet)."""
    def grain(nt):
        noise = nt.nodes.new("ShaderNodeTexNoise")
        noise.inputs["Scale"].default_value = 40.0
        noise.inputs["Detail"].default_value = 4.0
        return noise.outputs["Fac"]
    return ramped_material("table", 0.6, 0.3, grain, (0.12, 0.06, 0.03), (0.35, 0.2, 0.1))


def chrome_material(reflectance, model):
    mat = bpy.data.materials.new("chrome")
    mat.use_nodes = True
    nt = mat.node_tree
    if model == "glossy":
        nt.nodes.remove(nt.nodes["Principled BSDF"])
        glossy = nt.nodes.new("ShaderNodeBsdfGlossy")
        glossy.inputs["Color"].default_value = (reflectance, reflectance, reflectance, 1.0)
        glossy.inputs["Roughness"].default_value = 0.0
        nt.links.new(glossy.outputs["BSDF"], nt.nodes["Material Output"].inputs["Surface"])
        return mat
    bsdf = nt.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (reflectance, reflectance, reflectance, 1.0)
    bsdf.inputs["Metallic"].default_value = 1.0
    bsdf.inputs["Roughness"].default_value = 0.0
    return mat


def look_at(cam_pos, target):
    """Blender camera (looks along its -z, +y up) at cam_pos toward target, world +z up."""
    forward = (target - cam_pos).normalized()
    right = forward.cross(Vector((0, 0, 1))).normalized()
    up = right.cross(forward)
    rot = Matrix((right, up, -forward)).transposed()  # columns: the camera's x, y, z in M
    return Matrix.Translation(cam_pos) @ rot.to_4x4()


def T_cm_of(cam_matrix_world):
    """Marker-to-camera pose in OpenCV's camera frame (x right, y down, z forward)."""
    R_wb = cam_matrix_world.to_3x3()          # Blender camera axes in M
    C = cam_matrix_world.translation
    flip = Matrix(((1, 0, 0), (0, -1, 0), (0, 0, -1)))
    R = flip @ R_wb.transposed()
    t = -(R @ C)
    return [R[i][j] for i in range(3) for j in range(3)], [t[0], t[1], t[2]]


def main():
    a = parse_args()
    rig = json.load(open(a.rig))
    centre = Vector(rig["sphere"]["center_m"])
    radius = float(rig["sphere"]["radius_m"])
    (sx0, sy0, sx1, sy1), (page_w, page_h) = tag_square_mm(a.marker_svg)
    size_mm = 1000.0 * float(rig["marker"]["size_m"])
    if abs((sx1 - sx0) - size_mm) > 0.01:
        fail(f"{a.marker_svg}: black square {sx1 - sx0} mm, rig.json marker.size_m says {size_mm} mm")

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = a.samples
    scene.cycles.use_denoising = False
    scene.cycles.seed = 0
    scene.cycles.filter_width = a.filter_px
    scene.render.threads_mode = "FIXED"
    scene.render.threads = a.threads
    scene.render.resolution_x = a.width
    scene.render.resolution_y = a.height
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0
    scene.render.film_transparent = False
    scene.display_settings.display_device = "sRGB"
    scene.view_settings.view_transform = "Standard"  # Filmic off: codes follow the sRGB curve
    scene.view_settings.look = "None"
    scene.view_settings.exposure = a.exposure
    scene.view_settings.gamma = 1.0
    scene.render.dither_intensity = 0.0

    # World: the HDRI.
    world = bpy.data.worlds.new("world")
    scene.world = world
    world.use_nodes = True
    env = world.node_tree.nodes.new("ShaderNodeTexEnvironment")
    env.image = bpy.data.images.load(a.hdri)
    world.node_tree.links.new(env.outputs["Color"], world.node_tree.nodes["Background"].inputs["Color"])

    # The paper: the whole PNG page, the tag's centre at M's origin (SVG y runs down, M's +y up).
    mm = 0.001
    ox, oy = 0.5 * (sx0 + sx1), 0.5 * (sy0 + sy1)
    paper = make_plane("paper", -ox * mm, -(page_h - oy) * mm, (page_w - ox) * mm, oy * mm, 0.0)
    paper.data.materials.append(paper_material(a.marker_png))
    # The table 0.5 mm under the paper (its thickness), 1.6 m across.
    table = make_plane("table", -0.8, -0.8, 0.8, 0.8, -0.0005, uv=False)
    table.data.materials.append(table_material())

    # The ball: a fine UV sphere, smooth-shaded (its facets are 2 um inside a 30 mm ball).
    bpy.ops.mesh.primitive_uv_sphere_add(segments=512, ring_count=256, radius=radius, location=centre)
    ball = bpy.context.active_object
    ball.name = "ball"
    bpy.ops.object.shade_smooth()
    ball.data.materials.append(chrome_material(a.reflectance, a.mirror))
    if a.post_radius_m > 0:
        rp = a.post_radius_m
        top = centre.z - math.sqrt(max(radius * radius - rp * rp, 0.0)) + 0.001  # into the ball
        bpy.ops.mesh.primitive_cylinder_add(vertices=64, radius=rp, depth=top, location=(centre.x, centre.y, 0.5 * top))
        post = bpy.context.active_object
        post.name = "post"
        bpy.ops.object.shade_smooth()
        post.data.materials.append(diffuse_material("post", (0.05, 0.05, 0.05)))

    # The camera: pinhole, square pixels, the principal point at the image's centre.
    cam_data = bpy.data.cameras.new("camera")
    cam_data.type = "PERSP"
    cam_data.sensor_fit = "HORIZONTAL"
    cam_data.sensor_width = 36.0
    cam_data.lens = a.focal_px * cam_data.sensor_width / a.width
    cam_data.shift_x = cam_data.shift_y = 0.0
    cam_data.clip_start = 0.01
    cam = bpy.data.objects.new("camera", cam_data)
    scene.collection.objects.link(cam)
    scene.camera = cam

    os.makedirs(os.path.join(a.out, "png"), exist_ok=True)
    os.makedirs(os.path.join(a.out, "truth"), exist_ok=True)
    if a.jpeg_quality > 0:
        os.makedirs(os.path.join(a.out, "jpeg"), exist_ok=True)

    # Cycles samples pixel (i, j) over [i, i+1) x [j, j+1) of a raster whose centre is the
    # optical axis: in mrcal's convention (pixel centres at integers) cx = (W - 1) / 2.
    fx = a.width * cam_data.lens / cam_data.sensor_width
    cx, cy = 0.5 * (a.width - 1), 0.5 * (a.height - 1)
    with open(os.path.join(a.out, "camera.cameramodel"), "w") as f:
        f.write("# Blender Cycles pinhole camera (render_rig.py)\n{\n"
                "    'lensmodel':  'LENSMODEL_PINHOLE',\n"
                f"    'intrinsics': [ {fx!r}, {fx!r}, {cx!r}, {cy!r} ],\n"
                f"    'imagersize': [ {a.width}, {a.height} ],\n"
                "    'extrinsics': [ 0, 0, 0, 0, 0, 0 ],\n}\n")

    # Views around the rig, aimed between the tag and the ball; the elevation alternates.
    # Azimuths keep the ball from hiding the tag (the +x side, behind the ball, is left out).
    target = Vector((0.5 * centre.x, 0.5 * centre.y, 0.5 * centre.z))
    poses = []
    times = []
    for k in range(a.views):
        az = math.radians(90.0 + 180.0 * k / max(a.views - 1, 1))
        el = math.radians(40.0 if k % 2 == 0 else 55.0)
        d = a.distance_m
        pos = target + Vector((d * math.cos(el) * math.cos(az), d * math.cos(el) * math.sin(az), d * math.sin(el)))
        cam.matrix_world = look_at(pos, target)
        bpy.context.view_layer.update()
        name = f"view_{k}"
        t0 = time.time()
        scene.render.image_settings.file_format = "PNG"
        scene.render.image_settings.color_mode = "RGB"
        scene.render.image_settings.color_depth = "8"
        scene.render.filepath = os.path.join(a.out, "png", name + ".png")
        bpy.ops.render.render(write_still=True)
        times.append(time.time() - t0)
        if a.jpeg_quality > 0:
            scene.render.image_settings.file_format = "JPEG"
            scene.render.image_settings.quality = a.jpeg_quality
            bpy.data.images["Render Result"].save_render(os.path.join(a.out, "jpeg", name + ".jpg"), scene=scene)
        R, t = T_cm_of(cam.matrix_world)
        poses.append({"file": name + ".png", "R_cm": R, "t_cm_m": t})
        print(f"render_rig.py: {name} in {times[-1]:.1f} s", flush=True)

    with open(os.path.join(a.out, "truth", "poses.json"), "w") as f:
        json.dump({"poses": poses}, f, indent=1)
    ball_centre = ball.matrix_world.translation
    ball_radius = max(v.co.length for v in ball.data.vertices) * ball.matrix_world.to_scale()[0]
    with open(os.path.join(a.out, "truth", "scene.json"), "w") as f:
        json.dump({"sphere": {"center_m": list(ball_centre), "radius_m": ball_radius},
                   "marker": rig["marker"], "post_radius_m": a.post_radius_m,
                   "hdri": a.hdri, "width": a.width, "height": a.height, "focal_px": fx,
                   "samples": a.samples, "threads": a.threads,
                   "mirror": a.mirror, "filter_px": a.filter_px,
                   "render_s_per_frame": sum(times) / len(times)}, f, indent=1)


main()
