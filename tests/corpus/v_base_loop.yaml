base: v_base_loop.yaml
