/*
 * A legacy OpenGL program that draws issue 13's frames: the second peer
 * shadelab's speed is measured against, on the same driver (Mesa's llvmpipe,
 * the rasteriser lavapipe shares), in the same run.
 *
 * It is what the lecture's pipeline looks like written the old way: the
 * fixed-function lighting (glLight, glMaterial, glLightModel with a local
 * viewer, whose specular term is Blinn-Phong), glShadeModel(GL_SMOOTH), so
 * Gouraud, back faces culled, the sphere in buffer objects and one
 * glDrawElements per object. Fixed-function OpenGL has no per-fragment
 * lighting, so there is no Phong frame.
 *
 *   gl-grid FRAME.txt [--frames N] [--warmup W] [--png OUT.png]
 *
 * prints one JSON line with the median wall time of a frame (clear, draw,
 * glFinish; no readback, as `shadelab bench` times it). FRAME.txt is the
 * flat form of the obj_grid bench's FRAME.json that scripts/peer-bench
 * writes: one "key values..." line each, "object" once per sphere.
 *
 * Build: cc -O2 -o gl-grid gl-grid.c -lEGL -lOpenGL -lz -lm
 * (Debian: libegl-dev libopengl-dev zlib1g-dev, and libgl1-mesa-dri for llvmpipe).
 */
#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <zlib.h>

#define MAX_OBJECTS 256

struct object {
    float translate[3], ambient[3], diffuse[3], specular[3], exponent;
};

struct frame {
    char mesh[4096], shading[32];
    int width, height;
    float view_height, eye[3], near, far, light[3], global_ambient[3];
    int objects;
    struct object object[MAX_OBJECTS];
};

static void fail(const char *what, const char *detail) {
    fprintf(stderr, "gl-grid: %s%s%s\n", what, detail ? ": " : "", detail ? detail : "");
    exit(1);
}

static void *grown(void *p, size_t bytes) {
    void *q = realloc(p, bytes);
    if (!q) fail("out of memory", NULL);
    return q;
}

static void read_frame(const char *path, struct frame *f) {
    FILE *file = fopen(path, "r");
    if (!file) fail("cannot open", path);
    memset(f, 0, sizeof *f);
    char line[8192];
    while (fgets(line, sizeof line, file)) {
        struct object *o = &f->object[f->objects];
        if (sscanf(line, "mesh %4095s", f->mesh) == 1) continue;
        if (sscanf(line, "shading %31s", f->shading) == 1) continue;
        if (sscanf(line, "size %d %d", &f->width, &f->height) == 2) continue;
        if (sscanf(line, "ortho %f %f %f", &f->view_height, &f->near, &f->far) == 3) continue;
        if (sscanf(line, "eye %f %f %f", &f->eye[0], &f->eye[1], &f->eye[2]) == 3) continue;
        if (sscanf(line, "light %f %f %f", &f->light[0], &f->light[1], &f->light[2]) == 3)
            continue;
        if (sscanf(line, "global_ambient %f %f %f", &f->global_ambient[0],
                   &f->global_ambient[1], &f->global_ambient[2]) == 3)
            continue;
        if (!strncmp(line, "object ", 7) && f->objects == MAX_OBJECTS)
            fail("more objects than gl-grid holds (256)", path);
        if (sscanf(line, "object %f %f %f %f %f %f %f %f %f %f %f %f %f", &o->translate[0],
                   &o->translate[1], &o->translate[2], &o->ambient[0], &o->ambient[1],
                   &o->ambient[2], &o->diffuse[0], &o->diffuse[1], &o->diffuse[2],
                   &o->specular[0], &o->specular[1], &o->specular[2], &o->exponent) == 13) {
            f->objects++;
            continue;
        }
        fail("a line not understood", line);
    }
    fclose(file);
    if (!f->mesh[0] || f->width <= 0 || f->height <= 0 || f->objects == 0)
        fail("incomplete frame", path);
}

/* The OBJ's `v`, `vn` and `f a//a b//b c//c` lines: one index for both. */
static void read_obj(const char *path, float **vertices, int *vertex_count, uint32_t **indices,
                     int *index_count) {
    FILE *file = fopen(path, "r");
    if (!file) fail("cannot open", path);
    int positions = 0, normals = 0, capacity = 1024, index_capacity = 1024;
    float *v = grown(NULL, sizeof(float) * 6 * capacity);
    uint32_t *ix = grown(NULL, sizeof(uint32_t) * index_capacity);
    *index_count = 0;
    char line[1024];
    while (fgets(line, sizeof line, file)) {
        float x, y, z;
        if (line[0] == 'v' && line[1] == ' ' && sscanf(line + 2, "%f %f %f", &x, &y, &z) == 3) {
            if (positions == capacity) {
                capacity *= 2;
                v = grown(v, sizeof(float) * 6 * capacity);
            }
            v[6 * positions] = x, v[6 * positions + 1] = y, v[6 * positions + 2] = z;
            positions++;
        } else if (line[0] == 'v' && line[1] == 'n' &&
                   sscanf(line + 3, "%f %f %f", &x, &y, &z) == 3) {
            if (normals >= positions) fail("a normal before its position", path);
            v[6 * normals + 3] = x, v[6 * normals + 4] = y, v[6 * normals + 5] = z;
            normals++;
        } else if (line[0] == 'f' && line[1] == ' ') {
            unsigned a, an, b, bn, c, cn;
            if (sscanf(line + 2, "%u//%u %u//%u %u//%u", &a, &an, &b, &bn, &c, &cn) != 6 ||
                a != an || b != bn || c != cn || !a || !b || !c)
                fail("faces must be `f a//a b//b c//c`", path);
            if (*index_count + 3 > index_capacity) {
                index_capacity *= 2;
                ix = grown(ix, sizeof(uint32_t) * index_capacity);
            }
            ix[(*index_count)++] = a - 1, ix[(*index_count)++] = b - 1;
            ix[(*index_count)++] = c - 1;
        }
    }
    fclose(file);
    if (positions != normals) fail("one normal per position expected", path);
    for (int i = 0; i < *index_count; i++)
        if (ix[i] >= (uint32_t)positions) fail("a face index past the last vertex", path);
    *vertices = v, *vertex_count = positions, *indices = ix;
}

static double now_ms(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void put32(unsigned char *p, uint32_t v) {
    p[0] = v >> 24, p[1] = v >> 16, p[2] = v >> 8, p[3] = v;
}

static void chunk(FILE *out, const char *type, const unsigned char *data, uint32_t length) {
    unsigned char head[8];
    put32(head, length);
    memcpy(head + 4, type, 4);
    fwrite(head, 1, 8, out);
    fwrite(data, 1, length, out);
    uint32_t crc = crc32(crc32(0, (const unsigned char *)type, 4), data, length);
    put32(head, crc);
    fwrite(head, 1, 4, out);
}

/* An 8-bit RGB PNG of the frame, top row first. */
static void write_png(const char *path, int width, int height) {
    size_t row = 3 * (size_t)width;
    unsigned char *pixels = grown(NULL, row * height), *raw = grown(NULL, (row + 1) * height);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, pixels);
    for (int y = 0; y < height; y++) {
        raw[y * (row + 1)] = 0;
        memcpy(raw + y * (row + 1) + 1, pixels + (size_t)(height - 1 - y) * row, row);
    }
    uLongf packed_length = compressBound((row + 1) * height);
    unsigned char *packed = grown(NULL, packed_length);
    if (compress(packed, &packed_length, raw, (row + 1) * height) != Z_OK) fail("zlib", NULL);
    FILE *out = fopen(path, "wb");
    if (!out) fail("cannot write", path);
    fwrite("\x89PNG\r\n\x1a\n", 1, 8, out);
    unsigned char header[13] = {0};
    put32(header, width), put32(header + 4, height);
    header[8] = 8, header[9] = 2; /* 8 bits, RGB */
    chunk(out, "IHDR", header, 13);
    chunk(out, "IDAT", packed, packed_length);
    chunk(out, "IEND", NULL, 0);
    fclose(out);
    free(pixels), free(raw), free(packed);
}

static void context(void) {
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_display =
        (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    if (!get_display) fail("no eglGetPlatformDisplayEXT", NULL);
    EGLDisplay display = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
    if (!eglInitialize(display, NULL, NULL)) fail("eglInitialize failed", NULL);
    if (!eglBindAPI(EGL_OPENGL_API)) fail("no desktop OpenGL", NULL);
    EGLint attributes[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                           EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config;
    EGLint configs = 0;
    if (!eglChooseConfig(display, attributes, &config, 1, &configs) || configs == 0)
        fail("no EGL config", NULL);
    /* No version asked for: a compatibility context, with the fixed-function pipeline. */
    EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, NULL);
    if (context == EGL_NO_CONTEXT) fail("eglCreateContext failed", NULL);
    if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context))
        fail("eglMakeCurrent failed", NULL);
}

static void target(int width, int height) {
    GLuint framebuffer, colour, depth;
    glGenFramebuffers(1, &framebuffer);
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
    glGenRenderbuffers(1, &colour);
    glBindRenderbuffer(GL_RENDERBUFFER, colour);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour);
    glGenRenderbuffers(1, &depth);
    glBindRenderbuffer(GL_RENDERBUFFER, depth);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        fail("framebuffer incomplete", NULL);
    glViewport(0, 0, width, height);
}

/* The fixed-function state: projection, the light (placed in eye space by the
 * view matrix current when its position is set), the light model. */
static void lighting(const struct frame *f) {
    double half_h = f->view_height / 2, half_w = half_h * f->width / f->height;
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(-half_w, half_w, -half_h, half_h, f->near, f->far);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    glTranslatef(-f->eye[0], -f->eye[1], -f->eye[2]);
    GLfloat position[4] = {f->light[0], f->light[1], f->light[2], 1};
    GLfloat white[4] = {1, 1, 1, 1}, black[4] = {0, 0, 0, 1};
    GLfloat ambient[4] = {f->global_ambient[0], f->global_ambient[1], f->global_ambient[2], 1};
    glLightfv(GL_LIGHT0, GL_POSITION, position);
    glLightfv(GL_LIGHT0, GL_AMBIENT, black);
    glLightfv(GL_LIGHT0, GL_DIFFUSE, white);
    glLightfv(GL_LIGHT0, GL_SPECULAR, white);
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, ambient);
    glLightModeli(GL_LIGHT_MODEL_LOCAL_VIEWER, GL_TRUE);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glShadeModel(GL_SMOOTH);
    glEnable(GL_DEPTH_TEST);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glClearColor(0, 0, 0, 1);
}

static void draw(const struct frame *f, int index_count) {
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    for (int i = 0; i < f->objects; i++) {
        const struct object *o = &f->object[i];
        GLfloat a[4] = {o->ambient[0], o->ambient[1], o->ambient[2], 1};
        GLfloat d[4] = {o->diffuse[0], o->diffuse[1], o->diffuse[2], 1};
        GLfloat s[4] = {o->specular[0], o->specular[1], o->specular[2], 1};
        glMaterialfv(GL_FRONT, GL_AMBIENT, a);
        glMaterialfv(GL_FRONT, GL_DIFFUSE, d);
        glMaterialfv(GL_FRONT, GL_SPECULAR, s);
        glMaterialf(GL_FRONT, GL_SHININESS, o->exponent);
        glPushMatrix();
        glTranslatef(o->translate[0], o->translate[1], o->translate[2]);
        glDrawElements(GL_TRIANGLES, index_count, GL_UNSIGNED_INT, 0);
        glPopMatrix();
    }
}

int main(int argc, char **argv) {
    if (argc < 2) fail("usage: gl-grid FRAME.txt [--frames N] [--warmup W] [--png OUT]", NULL);
    int frames = 20, warmup = 3;
    const char *png = NULL;
    if (argc % 2) fail("every option takes a value", argv[argc - 1]);
    for (int i = 2; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--frames")) frames = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--warmup")) warmup = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--png")) png = argv[i + 1];
        else fail("unknown option", argv[i]);
    }
    if (frames < 1) fail("--frames must be at least 1", NULL);
    static struct frame f;
    read_frame(argv[1], &f);
    if (strcmp(f.shading, "gouraud") != 0)
        fail("fixed-function OpenGL lights per vertex only: shading must be gouraud", f.shading);
    float *vertices;
    uint32_t *indices;
    int vertex_count, index_count;
    read_obj(f.mesh, &vertices, &vertex_count, &indices, &index_count);

    context();
    target(f.width, f.height);
    GLuint buffers[2];
    glGenBuffers(2, buffers);
    glBindBuffer(GL_ARRAY_BUFFER, buffers[0]);
    glBufferData(GL_ARRAY_BUFFER, sizeof(float) * 6 * vertex_count, vertices, GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, buffers[1]);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, sizeof(uint32_t) * index_count, indices,
                 GL_STATIC_DRAW);
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(3, GL_FLOAT, 6 * sizeof(float), (void *)0);
    glNormalPointer(GL_FLOAT, 6 * sizeof(float), (void *)(3 * sizeof(float)));
    lighting(&f);

    for (int i = 0; i < warmup; i++) {
        draw(&f, index_count);
        glFinish();
    }
    double *times = grown(NULL, sizeof(double) * frames);
    for (int i = 0; i < frames; i++) {
        double start = now_ms();
        draw(&f, index_count);
        glFinish();
        times[i] = now_ms() - start;
    }
    if (glGetError() != GL_NO_ERROR) fail("an OpenGL error", NULL);
    qsort(times, frames, sizeof(double), by_value);
    double median = frames % 2 ? times[frames / 2]
                               : (times[frames / 2 - 1] + times[frames / 2]) / 2;
    printf("{\"peer\": \"opengl\", \"renderer\": \"%s\", \"triangles\": %d, \"frames\": %d, "
           "\"wall_ms_median\": %.3f}\n",
           (const char *)glGetString(GL_RENDERER), f.objects * index_count / 3, frames, median);
    if (png) write_png(png, f.width, f.height);
    return 0;
}
