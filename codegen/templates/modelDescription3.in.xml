{#- modelDescription.xml of the FMI 3.0 FMU (codegen/fmu_xml.py): `variables` the layout
    (codegen/fmu_layout.py), `types` its Enumeration types, `outputs` the output variables. -#}
{% import "fmu_macros.in.xml" as m with context %}
{{ m.head(resolved, 3, identifier, guid) | chomp }}
  <CoSimulation
    modelIdentifier={{ identifier | a }}
    needsExecutionTool="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"
    providesDirectionalDerivatives="false"
    providesAdjointDerivatives="false"
    providesPerElementDependencies="false"
    canHandleVariableCommunicationStepSize="true"
    fixedInternalStepSize={{ resolved.model.period_s | c_double | a }}
    maxOutputDerivativeOrder="0"
    providesIntermediateUpdate="false"
{# with on_fault = end and earlyReturnAllowed, doStep returns at the fault's instant #}
    mightReturnEarlyFromDoStep="true"
    canReturnEarlyAfterIntermediateUpdate="false"
    hasEventMode="false"
    providesEvaluateDiscreteStates="false"/>
{{ m.units(variables) | chomp }}
  <TypeDefinitions>
{% for t in types %}
    <EnumerationType name={{ t.name | a }} description={{ t.description | a }}>
{% for i in t.items %}
      <Item name={{ i.name | a }} value="{{ i.value }}" description={{ i.description | a }}/>
{% endfor %}
    </EnumerationType>
{% endfor %}
  </TypeDefinitions>
{{ m.categories_and_experiment(resolved, task) | chomp }}
  <ModelVariables>
{% for v in variables %}
{% set element = fmi3_types[v.type] %}
{% if v.count > 1 %}
    <{{ element }} {{ array_attributes(v) }}>
      <Dimension start="{{ v.count }}"/>
    </{{ element }}>
{% else %}
    <{{ element }} {{ array_attributes(v) }}/>
{% endif %}
{% endfor %}
{# as for FMI 2.0: no output depends directly on an input (FMI 3.0 2.4.8) #}
  </ModelVariables>
  <ModelStructure>
{% for v in outputs %}
    <Output valueReference="{{ v.vr }}" dependencies=""/>
{% endfor %}
{% for v in outputs %}
    <InitialUnknown valueReference="{{ v.vr }}" dependencies=""/>
{% endfor %}
  </ModelStructure>
</fmiModelDescription>
