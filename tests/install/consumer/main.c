/* Built against the installed ProbeTool (ctest install.consumer): the header compiles as C,
 * the library links and loads, and a call through the ABI gives its documented answer. */
#include <probetool/probetool.h>

#include <stdio.h>
#include <string.h>

int main(void) {
    int major = -1, minor = -1, patch = -1;
    pt_version(&major, &minor, &patch);
    if (major < 0 || minor < 0 || patch < 0) {
        fprintf(stderr, "pt_version gave %d.%d.%d\n", major, minor, patch);
        return 1;
    }
    /* A missing file is a status and a message naming it, not a crash. */
    pt_rig rig;
    memset(&rig, 0, sizeof rig);
    rig.struct_size = sizeof rig;
    pt_rig_defaults(&rig);
    const char* missing = "/nonexistent/probetool-consumer/rig.json";
    if (pt_rig_load(missing, &rig) == PT_OK || strstr(pt_last_error(), "rig.json") == NULL) {
        fprintf(stderr, "pt_rig_load(%s) gave no error naming the file: %s\n", missing, pt_last_error());
        return 1;
    }
    if (rig.marker_size_m <= 0) {
        fprintf(stderr, "pt_rig_defaults: marker size %g\n", rig.marker_size_m);
        return 1;
    }
    printf("probetool %d.%d.%d\n", major, minor, patch);
    return 0;
}
