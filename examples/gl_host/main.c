/*
 * gl_host: spume in a window. A GLFW window with an OpenGL 3.3 core context, a dam break in a
 * 1 m x 0.5 m x 0.5 m tank, and an orbiting camera whose own view and projection matrices (built
 * here: lookAt and perspective, column-major, OpenGL clip depth -1..1) are drawn with and are given
 * to spume_sim_set_projection_matrix every frame, so the foam is found from what the window shows.
 * Water is drawn as blue points, foam as white points; the window title and stdout show the frame
 * time and the simulation's share of it.
 *
 *   gl_host [--frames N] [--screenshot out.png] [--check] [--min-foam-pixels K]
 *           [--scene file.toml [--size NAME]] [--no-vsync]
 *
 * --frames N         exit after N frames (default: run until the window is closed or Esc)
 * --screenshot PATH  write the last frame (glReadPixels) to PATH as PNG
 * --check            exit 1 unless the last frame has foam: the foam buffer is not empty, at
 *                    least K near-white pixels (--min-foam-pixels, default 200) are on screen,
 *                    and so are 1000 blue (water) ones; with --check or --screenshot, N is 60
 *                    unless given
 * --scene FILE       a scene file (one of scenes/) instead of the built-in dam break; --size picks
 *                    one of its [size.NAME] tables. The camera still orbits the scene's domain.
 *
 * GL functions are loaded with glfwGetProcAddress (no loader library); GL/glcorearb.h gives only
 * their types. The simulation steps 1/60 s per frame whatever the frame takes, so a run of N frames
 * is the same simulation at any frame rate (and, spume being deterministic, with any worker count). Headless: xvfb-run -a -s "-screen 0 1024x768x24"
 * ./gl_host --frames 60 --screenshot gl_host.png --check   (Mesa's llvmpipe renders it).
 */
#include "png.h"
#include "spume.h"

#define GLFW_INCLUDE_GLCOREARB /* GL/glcorearb.h: types and enums, no prototypes */
#include <GLFW/glfw3.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define WIDTH 800
#define HEIGHT 600
#define DT (1.0f / 60.0f)
#define PI_F 3.14159265f

/* ---- OpenGL 3.3 entry points, loaded with glfwGetProcAddress --------------------------------- */

#define GL_FUNCTIONS(X)                                                                            \
    X(PFNGLGETSTRINGPROC, glGetString)                                                             \
    X(PFNGLVIEWPORTPROC, glViewport)                                                               \
    X(PFNGLCLEARCOLORPROC, glClearColor)                                                           \
    X(PFNGLCLEARPROC, glClear)                                                                     \
    X(PFNGLENABLEPROC, glEnable)                                                                   \
    X(PFNGLDEPTHFUNCPROC, glDepthFunc)                                                             \
    X(PFNGLDEPTHMASKPROC, glDepthMask)                                                             \
    X(PFNGLDISABLEPROC, glDisable)                                                                 \
    X(PFNGLBLENDFUNCPROC, glBlendFunc)                                                             \
    X(PFNGLPIXELSTOREIPROC, glPixelStorei)                                                         \
    X(PFNGLREADBUFFERPROC, glReadBuffer)                                                           \
    X(PFNGLREADPIXELSPROC, glReadPixels)                                                           \
    X(PFNGLGETERRORPROC, glGetError)                                                               \
    X(PFNGLCREATESHADERPROC, glCreateShader)                                                       \
    X(PFNGLSHADERSOURCEPROC, glShaderSource)                                                       \
    X(PFNGLCOMPILESHADERPROC, glCompileShader)                                                     \
    X(PFNGLGETSHADERIVPROC, glGetShaderiv)                                                         \
    X(PFNGLGETSHADERINFOLOGPROC, glGetShaderInfoLog)                                               \
    X(PFNGLDELETESHADERPROC, glDeleteShader)                                                       \
    X(PFNGLCREATEPROGRAMPROC, glCreateProgram)                                                     \
    X(PFNGLATTACHSHADERPROC, glAttachShader)                                                       \
    X(PFNGLLINKPROGRAMPROC, glLinkProgram)                                                         \
    X(PFNGLGETPROGRAMIVPROC, glGetProgramiv)                                                       \
    X(PFNGLGETPROGRAMINFOLOGPROC, glGetProgramInfoLog)                                             \
    X(PFNGLDELETEPROGRAMPROC, glDeleteProgram)                                                     \
    X(PFNGLUSEPROGRAMPROC, glUseProgram)                                                           \
    X(PFNGLGETUNIFORMLOCATIONPROC, glGetUniformLocation)                                           \
    X(PFNGLUNIFORMMATRIX4FVPROC, glUniformMatrix4fv)                                               \
    X(PFNGLUNIFORM1FPROC, glUniform1f)                                                             \
    X(PFNGLUNIFORM1IPROC, glUniform1i)                                                             \
    X(PFNGLGENVERTEXARRAYSPROC, glGenVertexArrays)                                                 \
    X(PFNGLBINDVERTEXARRAYPROC, glBindVertexArray)                                                 \
    X(PFNGLDELETEVERTEXARRAYSPROC, glDeleteVertexArrays)                                           \
    X(PFNGLGENBUFFERSPROC, glGenBuffers)                                                           \
    X(PFNGLBINDBUFFERPROC, glBindBuffer)                                                           \
    X(PFNGLBUFFERDATAPROC, glBufferData)                                                           \
    X(PFNGLDELETEBUFFERSPROC, glDeleteBuffers)                                                     \
    X(PFNGLVERTEXATTRIBPOINTERPROC, glVertexAttribPointer)                                         \
    X(PFNGLENABLEVERTEXATTRIBARRAYPROC, glEnableVertexAttribArray)                                 \
    X(PFNGLDRAWARRAYSPROC, glDrawArrays)

/* p_glClear etc.; the #defines let the code below read like ordinary GL. */
#define DECLARE(type, name) static type p_##name;
GL_FUNCTIONS(DECLARE)
#undef DECLARE
#define glGetString p_glGetString
#define glViewport p_glViewport
#define glClearColor p_glClearColor
#define glClear p_glClear
#define glEnable p_glEnable
#define glDepthFunc p_glDepthFunc
#define glDepthMask p_glDepthMask
#define glDisable p_glDisable
#define glBlendFunc p_glBlendFunc
#define glPixelStorei p_glPixelStorei
#define glReadBuffer p_glReadBuffer
#define glReadPixels p_glReadPixels
#define glGetError p_glGetError
#define glCreateShader p_glCreateShader
#define glShaderSource p_glShaderSource
#define glCompileShader p_glCompileShader
#define glGetShaderiv p_glGetShaderiv
#define glGetShaderInfoLog p_glGetShaderInfoLog
#define glDeleteShader p_glDeleteShader
#define glCreateProgram p_glCreateProgram
#define glAttachShader p_glAttachShader
#define glLinkProgram p_glLinkProgram
#define glGetProgramiv p_glGetProgramiv
#define glGetProgramInfoLog p_glGetProgramInfoLog
#define glDeleteProgram p_glDeleteProgram
#define glUseProgram p_glUseProgram
#define glGetUniformLocation p_glGetUniformLocation
#define glUniformMatrix4fv p_glUniformMatrix4fv
#define glUniform1f p_glUniform1f
#define glUniform1i p_glUniform1i
#define glGenVertexArrays p_glGenVertexArrays
#define glBindVertexArray p_glBindVertexArray
#define glDeleteVertexArrays p_glDeleteVertexArrays
#define glGenBuffers p_glGenBuffers
#define glBindBuffer p_glBindBuffer
#define glBufferData p_glBufferData
#define glDeleteBuffers p_glDeleteBuffers
#define glVertexAttribPointer p_glVertexAttribPointer
#define glEnableVertexAttribArray p_glEnableVertexAttribArray
#define glDrawArrays p_glDrawArrays

static int load_gl(void)
{
    int missing = 0;
#define LOAD(type, name)                                                                           \
    p_##name = (type)glfwGetProcAddress(#name);                                                    \
    if (p_##name == NULL) {                                                                        \
        fprintf(stderr, "gl_host: OpenGL function %s not found\n", #name);                         \
        missing = 1;                                                                               \
    }
    GL_FUNCTIONS(LOAD)
#undef LOAD
    return missing ? -1 : 0;
}

/* ---- errors ----------------------------------------------------------------------------------- */

static void check(const SpumeSim *sim, SpumeStatus status, const char *what)
{
    char message[512];
    if (status == SPUME_OK)
        return;
    spume_last_error(sim, message, sizeof message);
    fflush(stdout);
    fprintf(stderr, "gl_host: %s failed: %s: %s\n", what, spume_status_name(status), message);
    exit(1);
}

static void glfw_error(int code, const char *description)
{
    fprintf(stderr, "gl_host: GLFW error 0x%x: %s\n", code, description);
}

static void log_to_stderr(void *user_data, uint32_t level, const char *message)
{
    (void)user_data;
    fprintf(stderr, "spume %s: %s\n", level == SPUME_LOG_ERROR ? "error" : "warning", message);
}

/* ---- the camera: lookAt and perspective, column-major (element [4 * column + row]) -------------- */

static void look_at(float m[16], const float eye[3], const float target[3], const float up[3])
{
    float f[3], s[3], u[3], n;
    int i;
    for (i = 0; i < 3; i++)
        f[i] = target[i] - eye[i];
    n = sqrtf(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    for (i = 0; i < 3; i++)
        f[i] /= n;
    s[0] = f[1] * up[2] - f[2] * up[1]; /* s = f x up: right */
    s[1] = f[2] * up[0] - f[0] * up[2];
    s[2] = f[0] * up[1] - f[1] * up[0];
    n = sqrtf(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    for (i = 0; i < 3; i++)
        s[i] /= n;
    u[0] = s[1] * f[2] - s[2] * f[1]; /* u = s x f */
    u[1] = s[2] * f[0] - s[0] * f[2];
    u[2] = s[0] * f[1] - s[1] * f[0];
    memset(m, 0, 16 * sizeof(float));
    for (i = 0; i < 3; i++) { /* rows: right, up, -forward (a right-handed view looks down -z) */
        m[4 * i + 0] = s[i];
        m[4 * i + 1] = u[i];
        m[4 * i + 2] = -f[i];
    }
    m[12] = -(s[0] * eye[0] + s[1] * eye[1] + s[2] * eye[2]);
    m[13] = -(u[0] * eye[0] + u[1] * eye[1] + u[2] * eye[2]);
    m[14] = f[0] * eye[0] + f[1] * eye[1] + f[2] * eye[2];
    m[15] = 1.0f;
}

/* OpenGL's perspective: view z = -near -> clip depth -1, z = -far -> +1. */
static void perspective(float m[16], float fov_y, float aspect, float near_plane, float far_plane)
{
    const float t = 1.0f / tanf(0.5f * fov_y);
    memset(m, 0, 16 * sizeof(float));
    m[0] = t / aspect;
    m[5] = t;
    m[10] = (far_plane + near_plane) / (near_plane - far_plane);
    m[11] = -1.0f;
    m[14] = 2.0f * far_plane * near_plane / (near_plane - far_plane);
}

/* ---- shaders ------------------------------------------------------------------------------------ */

/* Points as shaded spheres: the point size is the particle's projected diameter (never under
 * min_size pixels); the fragment shader cuts the square to a disc and shades it. Water (is_foam 0)
 * is coloured by its speed; foam (value = SPUME_FOAM_KIND_*) is white and blended with `alpha`, so
 * that dense foam reads white and a lone particle as a fleck. Foam other than bubbles is pulled
 * `lift` metres toward the eye, so foam on the surface sits on the water points, not in them;
 * bubbles stay where they are, under the water, and are a pale blue. */
static const char *POINT_VS =
    "#version 330 core\n"
    "layout(location = 0) in vec3 position;\n"
    "layout(location = 1) in float value;\n" /* water: speed (m/s); foam: its kind */
    "uniform mat4 view;\n"
    "uniform mat4 projection;\n"
    "uniform float radius;\n"
    "uniform float viewport_height;\n"
    "uniform float min_size;\n"
    "uniform float lift;\n"
    "uniform int is_foam;\n"
    "out vec3 colour;\n"
    "void main() {\n"
    "    vec4 v = view * vec4(position, 1.0);\n"
    "    bool bubble = value > 2.5;\n"
    "    if (is_foam != 0 && !bubble) v.xyz += normalize(-v.xyz) * lift;\n"
    "    gl_Position = projection * v;\n"
    "    gl_PointSize = max(min_size, radius * projection[1][1] * viewport_height"
    " / gl_Position.w);\n"
    "    if (is_foam == 0)\n"
    "        colour = mix(vec3(0.04, 0.2, 0.5), vec3(0.2, 0.55, 0.95), clamp(value / 2.0, 0.0, 1.0));\n"
    "    else\n"
    "        colour = bubble ? vec3(0.7, 0.85, 0.95) : vec3(1.0);\n"
    "}\n";

static const char *POINT_FS =
    "#version 330 core\n"
    "in vec3 colour;\n"
    "uniform int is_foam;\n"
    "uniform float alpha;\n"
    "out vec4 frag;\n"
    "void main() {\n"
    "    vec2 p = 2.0 * gl_PointCoord - 1.0;\n"
    "    float r2 = dot(p, p);\n"
    "    if (r2 > 1.0) discard;\n"
    "    vec3 n = vec3(p.x, -p.y, sqrt(1.0 - r2));\n"
    "    float light = 0.55 + 0.45 * max(dot(n, normalize(vec3(0.3, 0.8, 0.5))), 0.0);\n"
    "    frag = is_foam != 0 ? vec4(colour, alpha) : vec4(colour * light, 1.0);\n"
    "}\n";

/* The tank's edges. */
static const char *LINE_VS = "#version 330 core\n"
                             "layout(location = 0) in vec3 position;\n"
                             "uniform mat4 view;\n"
                             "uniform mat4 projection;\n"
                             "void main() { gl_Position = projection * view * vec4(position, 1.0); }\n";
static const char *LINE_FS = "#version 330 core\n"
                             "out vec4 frag;\n"
                             "void main() { frag = vec4(0.45, 0.48, 0.55, 1.0); }\n";

static GLuint compile(GLenum kind, const char *source)
{
    GLuint shader = glCreateShader(kind);
    GLint ok = 0;
    glShaderSource(shader, 1, &source, NULL);
    glCompileShader(shader);
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048];
        glGetShaderInfoLog(shader, sizeof log, NULL, log);
        fprintf(stderr, "gl_host: shader compile failed:\n%s\n", log);
        exit(1);
    }
    return shader;
}

static GLuint program(const char *vs, const char *fs)
{
    GLuint p = glCreateProgram(), v = compile(GL_VERTEX_SHADER, vs),
           f = compile(GL_FRAGMENT_SHADER, fs);
    GLint ok = 0;
    glAttachShader(p, v);
    glAttachShader(p, f);
    glLinkProgram(p);
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[2048];
        glGetProgramInfoLog(p, sizeof log, NULL, log);
        fprintf(stderr, "gl_host: shader link failed:\n%s\n", log);
        exit(1);
    }
    glDeleteShader(v);
    glDeleteShader(f);
    return p;
}

/* ---- the scene ---------------------------------------------------------------------------------- */

typedef struct Options {
    int frames; /* 0 = until closed */
    const char *screenshot;
    int check;
    long min_foam_pixels;
    const char *scene;
    const char *size;
    int vsync;
} Options;

static void usage(void)
{
    fprintf(stderr, "usage: gl_host [--frames N] [--screenshot out.png] [--check] "
                    "[--min-foam-pixels K] [--scene file.toml [--size NAME]] [--no-vsync]\n");
    exit(2);
}

static Options parse(int argc, char **argv)
{
    Options o = {0, NULL, 0, 200, NULL, NULL, 1};
    int i;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        int has_value = i + 1 < argc;
        if (strcmp(a, "--frames") == 0 && has_value)
            o.frames = atoi(argv[++i]);
        else if (strcmp(a, "--screenshot") == 0 && has_value)
            o.screenshot = argv[++i];
        else if (strcmp(a, "--check") == 0)
            o.check = 1;
        else if (strcmp(a, "--min-foam-pixels") == 0 && has_value)
            o.min_foam_pixels = atol(argv[++i]);
        else if (strcmp(a, "--scene") == 0 && has_value)
            o.scene = argv[++i];
        else if (strcmp(a, "--size") == 0 && has_value)
            o.size = argv[++i];
        else if (strcmp(a, "--no-vsync") == 0)
            o.vsync = 0;
        else
            usage();
    }
    if (o.frames < 0 || o.min_foam_pixels < 0)
        usage();
    if ((o.screenshot || o.check) && o.frames == 0)
        o.frames = 60; /* a screenshot or a check needs a last frame */
    return o;
}

/* The built-in scene: a dam break, a 0.3 x 0.4 x 0.5 m column released in a 1 x 0.5 x 0.5 m tank,
 * on a coarse grid (32 x 16 x 16 cells of 3.125 cm, about 15 600 particles) so that a step takes
 * tens of milliseconds on two cores. */
static SpumeSim *create_sim(const Options *o)
{
    SpumeSim *sim = NULL;
    if (o->scene != NULL) {
        check(NULL, spume_sim_create_from_scene_file(o->scene, o->size, &sim),
              "spume_sim_create_from_scene_file");
        check(sim, spume_sim_set_log_callback(sim, log_to_stderr, NULL),
              "spume_sim_set_log_callback");
    } else {
        SpumeSimDesc desc;
        const float lo[3] = {0.0f, 0.0f, 0.0f}, hi[3] = {0.3f, 0.4f, 0.5f}, still[3] = {0, 0, 0};
        check(NULL, SPUME_SIM_DESC_INIT(&desc), "SPUME_SIM_DESC_INIT");
        desc.domain_max[0] = 1.0f;
        desc.domain_max[1] = 0.5f;
        desc.domain_max[2] = 0.5f;
        desc.cell_size = 1.0f / 32.0f;
        desc.log_callback = log_to_stderr;
        /* A water particle is about 12 pixels across on this grid: screen map nodes every 4
         * pixels (default 2) still resolve its surface, at a quarter of the map cost. */
        desc.projective_spacing = 4.0f;
        check(NULL, spume_sim_create(&desc, &sim), "spume_sim_create");
        check(sim, spume_sim_add_fluid_box(sim, lo, hi, still), "spume_sim_add_fluid_box");
    }
    return sim;
}

/* ---- the frame's pixels --------------------------------------------------------------------------- */

typedef struct PixelCounts {
    long foam;  /* near-white: every channel >= 200 */
    long water; /* blue: b > 100 and b > r + 60 */
} PixelCounts;

static PixelCounts count_pixels(const uint8_t *rgb, size_t pixels)
{
    PixelCounts c = {0, 0};
    size_t i;
    for (i = 0; i < pixels; i++) {
        const uint8_t r = rgb[3 * i], g = rgb[3 * i + 1], b = rgb[3 * i + 2];
        if (r >= 200 && g >= 200 && b >= 200)
            c.foam++;
        else if (b > 100 && b > r + 60)
            c.water++;
    }
    return c;
}

/* glReadPixels of the back buffer (the frame just drawn, before the swap), rows flipped so that
 * row 0 is the top of the image. */
static uint8_t *read_frame(int width, int height)
{
    const size_t row = 3 * (size_t)width;
    uint8_t *rgb = malloc(row * (size_t)height), *tmp = malloc(row);
    int y;
    if (rgb == NULL || tmp == NULL) {
        fprintf(stderr, "gl_host: out of memory\n");
        exit(1);
    }
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_BACK);
    glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, rgb);
    for (y = 0; y < height / 2; y++) {
        memcpy(tmp, rgb + row * (size_t)y, row);
        memcpy(rgb + row * (size_t)y, rgb + row * (size_t)(height - 1 - y), row);
        memcpy(rgb + row * (size_t)(height - 1 - y), tmp, row);
    }
    free(tmp);
    return rgb;
}

static int compare_floats(const void *a, const void *b)
{
    const float x = *(const float *)a, y = *(const float *)b;
    return (x > y) - (x < y);
}

/* ---- main ----------------------------------------------------------------------------------------- */

int main(int argc, char **argv)
{
    const Options opt = parse(argc, argv);
    SpumeSim *sim;
    SpumeSimInfo info;
    GLFWwindow *window;
    GLuint points, lines, vao, vbo[2], box_vao, box_vbo;
    float *attribute = NULL; /* per-point second attribute: water speed or foam kind */
    size_t attribute_cap = 0;
    float centre[3], extent, *frame_ms, *sim_ms;
    uint8_t *last_frame = NULL;
    size_t last_foam_count = 0, last_water_count = 0;
    uint32_t last_by_kind[4] = {0, 0, 0, 0};
    double previous;
    int frame, fb_width = WIDTH, fb_height = HEIGHT, i;

    setvbuf(stdout, NULL, _IOLBF, 0); /* the readout streams, also into a pipe or a CI log */
    if (spume_abi_version() != SPUME_ABI_VERSION) {
        fprintf(stderr, "gl_host: libspume has ABI %u, spume.h %d: rebuild against the same one\n",
                spume_abi_version(), SPUME_ABI_VERSION);
        return 1;
    }
    sim = create_sim(&opt);
    SPUME_SIM_INFO_INIT(&info);
    check(sim, spume_sim_get_info(sim, &info), "spume_sim_get_info");
    for (i = 0; i < 3; i++)
        centre[i] = 0.5f * (info.domain_min[i] + info.domain_max[i]);
    extent = info.domain_max[0] - info.domain_min[0];
    for (i = 1; i < 3; i++)
        if (info.domain_max[i] - info.domain_min[i] > extent)
            extent = info.domain_max[i] - info.domain_min[i];
    centre[1] = info.domain_min[1] + 0.3f * (info.domain_max[1] - info.domain_min[1]);
    printf("gl_host: spume %s, grid %u x %u x %u, particle radius %.4f m, %u workers\n",
           spume_version_string(), info.resolution[0], info.resolution[1], info.resolution[2],
           info.particle_radius, info.worker_count);

    glfwSetErrorCallback(glfw_error);
    if (!glfwInit()) {
        fprintf(stderr, "gl_host: glfwInit failed (no display? try xvfb-run)\n");
        return 1;
    }
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
    window = glfwCreateWindow(WIDTH, HEIGHT, "spume gl_host", NULL, NULL);
    if (window == NULL) {
        fprintf(stderr, "gl_host: could not create an OpenGL 3.3 core window\n");
        glfwTerminate();
        return 1;
    }
    glfwMakeContextCurrent(window);
    glfwSwapInterval(opt.vsync && opt.frames == 0 ? 1 : 0);
    if (load_gl() != 0)
        return 1;
    printf("gl_host: OpenGL %s, %s\n", (const char *)glGetString(GL_VERSION),
           (const char *)glGetString(GL_RENDERER));

    points = program(POINT_VS, POINT_FS);
    lines = program(LINE_VS, LINE_FS);
    glGenVertexArrays(1, &vao);
    glGenBuffers(2, vbo);
    glBindVertexArray(vao);
    glBindBuffer(GL_ARRAY_BUFFER, vbo[0]);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, NULL);
    glEnableVertexAttribArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, vbo[1]);
    glVertexAttribPointer(1, 1, GL_FLOAT, GL_FALSE, 0, NULL);
    glEnableVertexAttribArray(1);

    { /* the tank: 12 edges of the domain box */
        float box[24 * 3];
        int e, n = 0;
        for (e = 0; e < 12; e++) {
            const int axis = e / 4, a = (axis + 1) % 3, b = (axis + 2) % 3;
            int end;
            for (end = 0; end < 2; end++) {
                float *p = box + 3 * n++;
                p[axis] = end ? info.domain_max[axis] : info.domain_min[axis];
                p[a] = (e & 1) ? info.domain_max[a] : info.domain_min[a];
                p[b] = (e & 2) ? info.domain_max[b] : info.domain_min[b];
            }
        }
        glGenVertexArrays(1, &box_vao);
        glGenBuffers(1, &box_vbo);
        glBindVertexArray(box_vao);
        glBindBuffer(GL_ARRAY_BUFFER, box_vbo);
        glBufferData(GL_ARRAY_BUFFER, sizeof box, box, GL_STATIC_DRAW);
        glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, NULL);
        glEnableVertexAttribArray(0);
    }

    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glEnable(GL_PROGRAM_POINT_SIZE);
    glClearColor(0.06f, 0.07f, 0.09f, 1.0f);

    frame_ms = calloc(opt.frames > 0 ? (size_t)opt.frames : 1, sizeof(float));
    sim_ms = calloc(opt.frames > 0 ? (size_t)opt.frames : 1, sizeof(float));
    if (frame_ms == NULL || sim_ms == NULL)
        return 1;

    previous = glfwGetTime();
    for (frame = 0; opt.frames == 0 || frame < opt.frames; frame++) {
        SpumeCameraDesc camera;
        SpumeWaterBuffer water;
        SpumeFoamBuffer foam;
        SpumeStats stats;
        const float up[3] = {0.0f, 1.0f, 0.0f};
        const float t = (float)frame * DT;
        const float azimuth = -0.55f + 0.35f * t, elevation = 0.5f, distance = 1.55f * extent;
        float eye[3];
        double t0, t1, now, step_ms, read_ms = 0.0;
        size_t p, need;
        const int is_last = opt.frames > 0 && frame == opt.frames - 1;
        char title[160];

        glfwPollEvents();
        if (glfwWindowShouldClose(window) || glfwGetKey(window, GLFW_KEY_ESCAPE) == GLFW_PRESS)
            break;
        glfwGetFramebufferSize(window, &fb_width, &fb_height);
        if (fb_width <= 0 || fb_height <= 0) { /* minimised: wait, and do not count the frame */
            glfwWaitEvents();
            previous = glfwGetTime();
            frame--;
            continue;
        }

        /* 1. This frame's camera, and the same matrices to spume. */
        eye[0] = centre[0] + distance * cosf(elevation) * sinf(azimuth);
        eye[1] = centre[1] + distance * sinf(elevation);
        eye[2] = centre[2] + distance * cosf(elevation) * cosf(azimuth);
        check(NULL, SPUME_CAMERA_DESC_INIT(&camera), "SPUME_CAMERA_DESC_INIT");
        camera.matrix_layout = SPUME_MATRIX_LAYOUT_DEFAULT;
        camera.clip_depth = SPUME_CLIP_DEPTH_NEG_ONE_TO_ONE;
        camera.flags = 0;
        look_at(camera.view, eye, centre, up);
        perspective(camera.projection, 45.0f * PI_F / 180.0f, (float)fb_width / (float)fb_height,
                    0.05f, 20.0f);
        camera.viewport_width = (uint32_t)fb_width;
        camera.viewport_height = (uint32_t)fb_height;

        /* 2. Step: the foam is found in this camera's screen space. */
        t0 = glfwGetTime();
        check(sim, spume_sim_set_projection_matrix(sim, &camera), "spume_sim_set_projection_matrix");
        check(sim, spume_sim_step(sim, DT), "spume_sim_step");
        t1 = glfwGetTime();
        step_ms = 1000.0 * (t1 - t0);
        SPUME_STATS_INIT(&stats);
        check(sim, spume_sim_get_stats(sim, &stats), "spume_sim_get_stats");
        check(sim, spume_sim_get_water_buffer(sim, &water), "spume_sim_get_water_buffer");
        check(sim, spume_sim_get_foam_buffer(sim, &foam), "spume_sim_get_foam_buffer");

        /* 3. Draw with the matrices spume was given. */
        glViewport(0, 0, fb_width, fb_height);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

        glUseProgram(lines);
        glUniformMatrix4fv(glGetUniformLocation(lines, "view"), 1, GL_FALSE, camera.view);
        glUniformMatrix4fv(glGetUniformLocation(lines, "projection"), 1, GL_FALSE,
                           camera.projection);
        glBindVertexArray(box_vao);
        glDrawArrays(GL_LINES, 0, 24);

        need = water.count > foam.count ? water.count : foam.count;
        if (need > attribute_cap) {
            float *grown = realloc(attribute, need * sizeof(float));
            if (grown == NULL) {
                fprintf(stderr, "gl_host: out of memory\n");
                return 1;
            }
            attribute = grown;
            attribute_cap = need;
        }

        glUseProgram(points);
        glUniformMatrix4fv(glGetUniformLocation(points, "view"), 1, GL_FALSE, camera.view);
        glUniformMatrix4fv(glGetUniformLocation(points, "projection"), 1, GL_FALSE,
                           camera.projection);
        glUniform1f(glGetUniformLocation(points, "viewport_height"), (float)fb_height);
        glBindVertexArray(vao);

        /* Water: positions and speeds (the views are valid until the next step: upload now). */
        for (p = 0; p < water.count; p++) {
            const float *v = water.velocities + 3 * p;
            attribute[p] = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        }
        glBindBuffer(GL_ARRAY_BUFFER, vbo[0]);
        glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(3 * water.count * sizeof(float)),
                     water.positions, GL_STREAM_DRAW);
        glBindBuffer(GL_ARRAY_BUFFER, vbo[1]);
        glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(water.count * sizeof(float)), attribute,
                     GL_STREAM_DRAW);
        glUniform1i(glGetUniformLocation(points, "is_foam"), 0);
        glUniform1f(glGetUniformLocation(points, "radius"), 1.2f * info.particle_radius);
        glUniform1f(glGetUniformLocation(points, "min_size"), 2.0f);
        glUniform1f(glGetUniformLocation(points, "lift"), 0.0f);
        glDrawArrays(GL_POINTS, 0, (GLsizei)water.count);

        /* Foam: positions and kinds, blended over the water it floats on (depth tested against
         * the water, not written: one colour, so the order of the points does not matter). */
        for (p = 0; p < foam.count; p++)
            attribute[p] = (float)foam.kinds[p];
        glBindBuffer(GL_ARRAY_BUFFER, vbo[0]);
        glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(3 * foam.count * sizeof(float)),
                     foam.positions, GL_STREAM_DRAW);
        glBindBuffer(GL_ARRAY_BUFFER, vbo[1]);
        glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(foam.count * sizeof(float)), attribute,
                     GL_STREAM_DRAW);
        glUniform1i(glGetUniformLocation(points, "is_foam"), 1);
        glUniform1f(glGetUniformLocation(points, "radius"), 0.4f * info.particle_radius);
        glUniform1f(glGetUniformLocation(points, "min_size"), 2.0f);
        glUniform1f(glGetUniformLocation(points, "lift"), 1.5f * info.particle_radius);
        glUniform1f(glGetUniformLocation(points, "alpha"), 0.6f);
        glEnable(GL_BLEND);
        glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
        glDepthMask(GL_FALSE);
        glDrawArrays(GL_POINTS, 0, (GLsizei)foam.count);
        glDepthMask(GL_TRUE);
        glDisable(GL_BLEND);

        if (glGetError() != GL_NO_ERROR) {
            fprintf(stderr, "gl_host: OpenGL error while drawing frame %d\n", frame);
            return 1;
        }

        /* 4. The last frame: read it back before the swap (the back buffer is undefined after). */
        if (is_last && (opt.screenshot || opt.check)) {
            double r0 = glfwGetTime();
            last_frame = read_frame(fb_width, fb_height);
            read_ms = 1000.0 * (glfwGetTime() - r0);
            last_foam_count = foam.count;
            last_water_count = water.count;
            memcpy(last_by_kind, stats.foam_by_kind, sizeof last_by_kind);
        }
        glfwSwapBuffers(window);

        /* 5. The readout: the frame (swap to swap, without the readback), the simulation. */
        now = glfwGetTime();
        {
            const double ms = 1000.0 * (now - previous) - read_ms;
            previous = now;
            if (opt.frames > 0) {
                frame_ms[frame] = (float)ms;
                sim_ms[frame] = (float)step_ms;
            }
            snprintf(title, sizeof title,
                     "spume gl_host  frame %.1f ms  sim %.1f ms (spume %.1f)  water %lu  foam %lu",
                     ms, step_ms, stats.ms_total, (unsigned long)water.count,
                     (unsigned long)foam.count);
            glfwSetWindowTitle(window, title);
            if (opt.frames > 0 || frame % 60 == 0)
                printf("frame %3d  t %.3f s  frame %6.1f ms  sim %6.1f ms (spume %6.1f: water "
                       "%5.1f, foam %5.1f)  water %lu  foam %lu\n",
                       frame + 1, stats.time, ms, step_ms, stats.ms_total, stats.ms_water,
                       stats.ms_total - stats.ms_water, (unsigned long)water.count,
                       (unsigned long)foam.count);
        }
    }

    if (opt.frames > 0 && frame > 1) {
        /* Frame 1 compiles shaders and warms caches: the summary leaves it out. */
        const int n = frame - 1;
        double frame_sum = 0.0, sim_sum = 0.0;
        for (i = 1; i < frame; i++) {
            frame_sum += frame_ms[i];
            sim_sum += sim_ms[i];
        }
        qsort(frame_ms + 1, (size_t)n, sizeof(float), compare_floats);
        qsort(sim_ms + 1, (size_t)n, sizeof(float), compare_floats);
        printf("gl_host: %d frames at %d x %d: frame mean %.1f ms (median %.1f, max %.1f), sim "
               "mean %.1f ms (median %.1f, max %.1f), so drawing about %.1f ms\n",
               frame, fb_width, fb_height, frame_sum / n, frame_ms[1 + n / 2], frame_ms[n],
               sim_sum / n, sim_ms[1 + n / 2], sim_ms[n], (frame_sum - sim_sum) / n);
    }

    {
        int status = 0;
        if (last_frame != NULL) {
            const PixelCounts c = count_pixels(last_frame, (size_t)fb_width * (size_t)fb_height);
            printf("gl_host: last frame: %ld foam pixels (near-white), %ld water pixels (blue); "
                   "%lu foam particles (spray %u, wave %u, surface %u, bubble %u), %lu water "
                   "particles\n",
                   c.foam, c.water, (unsigned long)last_foam_count, last_by_kind[0],
                   last_by_kind[1], last_by_kind[2], last_by_kind[3],
                   (unsigned long)last_water_count);
            if (opt.screenshot != NULL) {
                if (png_write_rgb(opt.screenshot, last_frame, (uint32_t)fb_width,
                                  (uint32_t)fb_height) != 0) {
                    perror(opt.screenshot);
                    status = 1;
                } else {
                    printf("gl_host: wrote %s\n", opt.screenshot);
                }
            }
            if (opt.check) {
                if (last_foam_count == 0 || c.foam < opt.min_foam_pixels || c.water < 1000) {
                    fprintf(stderr, "gl_host: check failed: want foam particles > 0 (got %lu), "
                                    ">= %ld foam pixels (got %ld), >= 1000 water pixels (got %ld)"
                                    "\n",
                            (unsigned long)last_foam_count, opt.min_foam_pixels, c.foam, c.water);
                    status = 1;
                } else {
                    printf("gl_host: check ok\n");
                }
            }
        } else if (opt.check) {
            fprintf(stderr, "gl_host: check failed: the window closed before the last frame\n");
            status = 1;
        }

        free(last_frame);
        free(attribute);
        free(frame_ms);
        free(sim_ms);
        glDeleteBuffers(2, vbo);
        glDeleteBuffers(1, &box_vbo);
        glDeleteVertexArrays(1, &vao);
        glDeleteVertexArrays(1, &box_vao);
        glDeleteProgram(points);
        glDeleteProgram(lines);
        glfwDestroyWindow(window);
        glfwTerminate();
        spume_sim_destroy(sim);
        return status;
    }
}
