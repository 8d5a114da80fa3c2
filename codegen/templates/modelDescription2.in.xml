{#- modelDescription.xml of the FMI 2.0 FMU (codegen/fmu_xml.py): `variables` the layout
    (codegen/fmu_layout.py), `types` its Enumeration types, `outputs` the outputs' 1-based indices. -#}
{% import "fmu_macros.in.xml" as m with context %}
{{ m.head(resolved, 2, identifier, guid) | chomp }}
  <CoSimulation
    modelIdentifier={{ identifier | a }}
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false">
    <SourceFiles>
{% for f in sources %}
      <File name={{ f | a }}/>
{% endfor %}
    </SourceFiles>
  </CoSimulation>
{{ m.units(variables) | chomp }}
  <TypeDefinitions>
{% for t in types %}
    <SimpleType name={{ t.name | a }} description={{ t.description | a }}>
      <Enumeration>
{% for i in t.items %}
        <Item name={{ i.name | a }} value="{{ i.value }}" description={{ i.description | a }}/>
{% endfor %}
      </Enumeration>
    </SimpleType>
{% endfor %}
  </TypeDefinitions>
{{ m.categories_and_experiment(resolved, task) | chomp }}
  <ModelVariables>
{% for v in variables %}
    <!-- {{ v.vr + 1 }} -->
    <ScalarVariable name={{ v.name | a }} valueReference="{{ v.vr }}" description={{ v.description | a }} causality="{{ v.causality }}" variability="{{ v.variability }}">
      <{{ v.type }}{{ scalar_attributes(v) }}/>
    </ScalarVariable>
{% endfor %}
{# Outputs change only at sample instants, from what the step saw there: between doSteps they
    depend on no input directly, hence the empty lists (FMI 2.0 2.2.8: no attribute would mean
    "depends on all knowns"). At initialization they are the resting zeros. #}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{% for i in outputs %}
      <Unknown index="{{ i }}" dependencies=""/>
{% endfor %}
    </Outputs>
    <InitialUnknowns>
{% for i in outputs %}
      <Unknown index="{{ i }}" dependencies=""/>
{% endfor %}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
