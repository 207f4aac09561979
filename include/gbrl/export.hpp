#pragma once
// Everything of gbrl's model export, in one include: the standalone C export (float and fixed
// point) and Graphviz drawings. The ensembles are in gbrl/gbrl.hpp, which this includes.

#include "gbrl/gbrl.hpp"

#include "gbrl/export/c_export.hpp"
#include "gbrl/export/graphviz.hpp"
