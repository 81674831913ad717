/*
 * core/isolation.cpp - segment wrenches from the sensor tree.
 */
#include "core/isolation.hpp"

namespace cd {
namespace iso {

void segment_wrenches(int nsensors, const int *parent, const int *dof, const double (*w_base)[6],
                      double (*out)[6], unsigned char *partial)
{
    for (int s = 0; s < nsensors; s++) {
        for (int i = 0; i < 6; i++)
            out[s][i] = w_base[s][i];
        if (partial)
            partial[s] = dof[s] != 6;
    }
    /* Each sensor's wrench leaves its parent's segment once: O(n). */
    for (int c = 0; c < nsensors; c++) {
        int s = parent[c];
        if (s < 0)
            continue;
        for (int i = 0; i < 6; i++)
            out[s][i] -= w_base[c][i];
        if (partial && dof[c] != 6)
            partial[s] = 1;
    }
}

bool sensor_tree_valid(int nsensors, const int *parent)
{
    for (int s = 0; s < nsensors; s++) {
        int a = parent[s], steps = 0;
        while (a >= 0) {
            if (a >= nsensors || a == s || ++steps > nsensors)
                return false;
            a = parent[a];
        }
        if (a < -1)
            return false;
    }
    return true;
}

} // namespace iso
} // namespace cd
