// The armada-torch module's one exported symbol (torch_engine.hpp); what it links stays hidden.

#include "../torch_engine.hpp"

extern "C" __attribute__((visibility("default"))) const armada::policy::TorchEngine* armada_torch_module() {
    using namespace armada::policy;
    static const TorchEngine engine{armada::module_abi(), torch_create, torch_load,  torch_save,       torch_clone,
                                    torch_encode,         torch_decode, torch_train, torch_set_threads};
    return &engine;
}
