<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="AspiActuator">
    <SourceFileSet language="C99">
      <SourceFile name="aspi_params.c"/>
      <SourceFile name="chatter.c"/>
      <SourceFile name="dynamics.c"/>
      <SourceFile name="fmi3_glue_instance.c"/>
      <SourceFile name="fmi3_glue_layer_cosim.c"/>
      <SourceFile name="fmi3_glue_layer_instance.c"/>
      <SourceFile name="fmi3_glue_layer_log.c"/>
      <SourceFile name="fmi3_glue_layer_state.c"/>
      <SourceFile name="fmi3_glue_layer_variables.c"/>
      <SourceFile name="fmi3_glue_state.c"/>
      <SourceFile name="fmi3_glue_unsupported.c"/>
      <SourceFile name="fmi3_glue_variables.c"/>
      <SourceFile name="hysteresis.c"/>
      <SourceFile name="inverse.c"/>
      <SourceFile name="pi_baseline.c"/>
      <SourceFile name="ppc.c"/>
      <SourceFile name="sensor.c"/>
      <SourceFile name="model.c"/>
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
